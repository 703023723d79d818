cmake_minimum_required(VERSION 3.25)
project(prism VERSION 0.1.0 LANGUAGES C CXX)

# Release by default: the planner's speed targets assume optimised builds.
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(PRISM_NATIVE "Optimise for the build machine's CPU (-march=native)" ON)
option(PRISM_BUILD_TESTS "Build the GoogleTest suite" ON)
option(PRISM_BUILD_BENCHMARKS "Build the Google Benchmark targets" ON)
option(PRISM_WITH_TRAINING "Build the libtorch trainers (prism train-wm / train-prior)" ON)

add_compile_options(-Wall -Wextra)
if(PRISM_NATIVE)
  add_compile_options(-march=native)
  # GCC 12's own AVX-512 intrinsic headers trip -W(maybe-)uninitialized on the
  # _mm512_undefined_* idiom when Eigen's packet code is inlined (GCC bug 105593,
  # fixed in GCC 13). The warnings point into avx512fintrin.h, not our code.
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
    include(CheckCXXSourceCompiles)
    set(CMAKE_REQUIRED_FLAGS "-march=native")
    check_cxx_source_compiles("#ifndef __AVX512F__\n#error no avx512\n#endif\nint main(){}" PRISM_HAS_AVX512)
    unset(CMAKE_REQUIRED_FLAGS)
    if(PRISM_HAS_AVX512)
      add_compile_options(-Wno-maybe-uninitialized -Wno-uninitialized)
    endif()
  endif()
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(spdlog REQUIRED)
find_package(Threads REQUIRED)

# Eigen's own threading is many times slower than one thread on these machines;
# parallelism is ours and explicit (across episodes or candidates).
add_library(prism_eigen INTERFACE)
target_link_libraries(prism_eigen INTERFACE Eigen3::Eigen)
target_compile_definitions(prism_eigen INTERFACE EIGEN_DONT_PARALLELIZE)

add_subdirectory(common)
add_subdirectory(common/tasks)
if(PRISM_WITH_TRAINING)
  # Imported targets are directory-scoped: find libtorch here so cli/ and tests/ see them too.
  find_package(Torch REQUIRED)
  add_subdirectory(train)
endif()
add_subdirectory(cli)
# The evaluation service (issue 5): statistics, prism-server, prism-worker.
add_subdirectory(common/stats)
add_subdirectory(server)
add_subdirectory(worker)
# The experiment suite (issue 6): prism reproduce, prism nightly.
add_subdirectory(experiments)

if(PRISM_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()

if(PRISM_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
