include(GoogleTest)

add_executable(prism_unit_tests
  unit/status_test.cc
  unit/random_test.cc
  unit/method_test.cc
  unit/planner_config_test.cc
  unit/prior_fusion_test.cc
  unit/planners_test.cc
  unit/action_scaler_test.cc
  unit/layers_test.cc
  unit/safetensors_test.cc
  unit/models_test.cc
  unit/latent_planner_test.cc
)
target_link_libraries(prism_unit_tests PRIVATE prism_common GTest::gtest_main)
gtest_discover_tests(prism_unit_tests DISCOVERY_TIMEOUT 60)

# Counts heap allocations with a replaced global operator new, so it gets its own binary.
add_executable(prism_alloc_tests unit/plan_allocation_test.cc)
target_link_libraries(prism_alloc_tests PRIVATE prism_common GTest::gtest_main)
gtest_discover_tests(prism_alloc_tests DISCOVERY_TIMEOUT 60)

# The CLI end to end: --help everywhere, demo and bench JSON.
add_test(NAME cli.help COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/help_test.sh $<TARGET_FILE:prism>)
add_test(NAME cli.probe COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/probe_test.sh $<TARGET_FILE:prism> ${PROJECT_SOURCE_DIR})
add_test(NAME cli.demo_and_bench_json COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/json_test.sh $<TARGET_FILE:prism>)
add_subdirectory(contract)
add_subdirectory(tasks)
add_subdirectory(evaluation)
if(PRISM_WITH_TRAINING)
  add_subdirectory(train)
  add_test(NAME cli.train COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/train_test.sh $<TARGET_FILE:prism>)
  add_test(NAME cli.world_model_stages COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/stages_test.sh $<TARGET_FILE:prism>)
endif()
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/server/CMakeLists.txt)
  add_subdirectory(server)
endif()
add_subdirectory(experiments)
add_test(NAME cli.collect COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/collect_test.sh $<TARGET_FILE:prism>)
