# The experiment suite: unit tests of its pieces, and prism reproduce / prism nightly end to end
# with the embedded server, real workers and a real SQLite file.
add_executable(prism_experiments_tests experiments_test.cc)
target_link_libraries(prism_experiments_tests PRIVATE prism_experiments GTest::gtest_main)
target_compile_definitions(prism_experiments_tests PRIVATE PRISM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(prism_experiments_tests DISCOVERY_TIMEOUT 60)

add_test(NAME experiments.nightly_catches_a_degraded_planner
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/nightly_test.sh $<TARGET_FILE:prism>)
add_test(NAME experiments.reproduce_end_to_end
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/reproduce_test.sh $<TARGET_FILE:prism> ${PROJECT_SOURCE_DIR})
set_tests_properties(experiments.nightly_catches_a_degraded_planner experiments.reproduce_end_to_end PROPERTIES TIMEOUT 300)
