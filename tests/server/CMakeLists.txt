# The evaluation service: unit tests of its pieces, then real server and worker
# processes on loopback with temporary SQLite files.
add_executable(prism_server_unit_tests stats_test.cc sweep_spec_test.cc job_store_test.cc)
target_link_libraries(prism_server_unit_tests PRIVATE prism_server GTest::gtest_main)
target_compile_definitions(prism_server_unit_tests PRIVATE PRISM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(prism_server_unit_tests DISCOVERY_TIMEOUT 60)

# Real prism-server processes; the tests find the binaries by path.
set(PRISM_SERVICE_BINS PRISM_SERVER_BIN="$<TARGET_FILE:prism-server>" PRISM_WORKER_BIN="$<TARGET_FILE:prism-worker>")
find_package(PkgConfig REQUIRED)
pkg_check_modules(TEST_HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
find_package(SQLite3 REQUIRED)

add_executable(prism_server_api_tests api_test.cc)
target_include_directories(prism_server_api_tests PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(prism_server_api_tests PRIVATE PkgConfig::TEST_HTTPLIB SQLite::SQLite3 nlohmann_json::nlohmann_json GTest::gtest_main)
target_compile_definitions(prism_server_api_tests PRIVATE ${PRISM_SERVICE_BINS})
add_dependencies(prism_server_api_tests prism-server)
gtest_discover_tests(prism_server_api_tests DISCOVERY_TIMEOUT 60)

add_executable(prism_server_concurrency_tests concurrency_test.cc)
target_include_directories(prism_server_concurrency_tests PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(prism_server_concurrency_tests PRIVATE PkgConfig::TEST_HTTPLIB nlohmann_json::nlohmann_json GTest::gtest_main)
target_compile_definitions(prism_server_concurrency_tests PRIVATE ${PRISM_SERVICE_BINS})
add_dependencies(prism_server_concurrency_tests prism-server)
gtest_discover_tests(prism_server_concurrency_tests DISCOVERY_TIMEOUT 60)

add_executable(prism_server_e2e_tests e2e_test.cc)
target_include_directories(prism_server_e2e_tests PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(prism_server_e2e_tests PRIVATE prism_evaluation PkgConfig::TEST_HTTPLIB SQLite::SQLite3 GTest::gtest_main)
target_compile_definitions(prism_server_e2e_tests PRIVATE ${PRISM_SERVICE_BINS})
add_dependencies(prism_server_e2e_tests prism-server prism-worker)
gtest_discover_tests(prism_server_e2e_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)

# A bounded (3 s) wrk load test of the claim endpoint; skipped when wrk is missing.
add_test(NAME server.load_claims COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/load_test.sh $<TARGET_FILE:prism-server> 3 8)
set_tests_properties(server.load_claims PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 60)
