# PushT task tests: physics, state round trips, success tests, rendering, expert.
include(GoogleTest)
add_executable(pusht_tests pusht_task_test.cc pusht_expert_test.cc)
target_link_libraries(pusht_tests PRIVATE prism_tasks GTest::gtest_main)
gtest_discover_tests(pusht_tests DISCOVERY_TIMEOUT 60)
