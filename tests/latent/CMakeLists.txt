# LatentPlanner: one plan call of every method over a world model.
add_executable(prism_latent_tests latent_planner_test.cc)
target_link_libraries(prism_latent_tests PRIVATE prism_latent GTest::gtest_main)
gtest_discover_tests(prism_latent_tests DISCOVERY_TIMEOUT 60)

# Counts heap allocations with a replaced global operator new, so it gets its own binary.
add_executable(prism_alloc_tests plan_allocation_test.cc)
target_link_libraries(prism_alloc_tests PRIVATE prism_latent GTest::gtest_main)
gtest_discover_tests(prism_alloc_tests DISCOVERY_TIMEOUT 60)
