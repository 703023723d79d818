# The wire contract (common/contract): parsers, round trips, mutated payloads.
add_executable(prism_contract_tests contract_test.cc)
target_link_libraries(prism_contract_tests PRIVATE prism_contract prism_tasks GTest::gtest_main)
gtest_discover_tests(prism_contract_tests DISCOVERY_TIMEOUT 60)
