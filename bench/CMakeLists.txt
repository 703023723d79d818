add_executable(plan_benchmark plan_benchmark.cc)
target_link_libraries(plan_benchmark PRIVATE prism_common benchmark::benchmark)

# The rollout's GEMM shapes per library (Eigen, libxsmm) and precision (fp32, bf16), and the fused
# bias + LayerNorm + GELU step against the separate steps.
add_executable(gemm_benchmark gemm_benchmark.cc)
target_link_libraries(gemm_benchmark PRIVATE prism_nn benchmark::benchmark)

# Per-task simulator benchmarks: env steps per second and ms per rendered frame.
foreach(task pusht cube)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${task}_benchmark.cc)
    add_executable(${task}_benchmark ${task}_benchmark.cc)
    target_link_libraries(${task}_benchmark PRIVATE prism_tasks benchmark::benchmark)
  endif()
endforeach()
