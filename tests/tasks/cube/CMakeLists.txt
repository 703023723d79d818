# Cube task tests: state replay, success test, IK, workspace, rendering, expert, registry.
include(GoogleTest)
add_executable(cube_tests
  ${CMAKE_CURRENT_SOURCE_DIR}/cube_task_test.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/cube_render_test.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/cube_expert_test.cc
)
target_link_libraries(cube_tests PRIVATE prism_tasks GTest::gtest_main)
gtest_discover_tests(cube_tests DISCOVERY_TIMEOUT 60)
