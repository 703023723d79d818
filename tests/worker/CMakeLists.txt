# The worker's assets and job runner, in-process (the HTTP loop is covered by tests/server/e2e_test.cc).
add_executable(prism_worker_tests eval_assets_test.cc)
target_link_libraries(prism_worker_tests PRIVATE prism_worker GTest::gtest_main)
gtest_discover_tests(prism_worker_tests DISCOVERY_TIMEOUT 60)
