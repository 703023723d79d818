# The planner core: method names, configuration, PoG fusion, MPPI and CEM, the action scaler.
add_executable(prism_planning_tests
  method_test.cc
  planner_config_test.cc
  prior_fusion_test.cc
  planners_test.cc
  action_scaler_test.cc
)
target_link_libraries(prism_planning_tests PRIVATE prism_planning GTest::gtest_main)
gtest_discover_tests(prism_planning_tests DISCOVERY_TIMEOUT 60)
