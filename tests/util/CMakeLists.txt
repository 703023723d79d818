# Status/StatusOr, the counter-based random numbers and helper processes.
add_executable(prism_util_tests
  status_test.cc
  random_test.cc
  subprocess_test.cc
)
target_link_libraries(prism_util_tests PRIVATE prism_util GTest::gtest_main)
gtest_discover_tests(prism_util_tests DISCOVERY_TIMEOUT 60)

# The build-time commit stamp (common/util/build_commit.cmake) and the binary's --version.
add_test(NAME util.build_commit COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/build_commit_test.sh
         ${PROJECT_SOURCE_DIR}/common/util/build_commit.cmake $<TARGET_FILE:prism> ${PROJECT_SOURCE_DIR})
