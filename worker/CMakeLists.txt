# prism-worker: the job loop (claim, heartbeat, run, report). Never opens SQLite.
find_package(PkgConfig REQUIRED)
pkg_check_modules(WORKER_HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)

add_library(prism_worker STATIC server_client.cc eval_assets.cc job_runner.cc worker.cc)
target_include_directories(prism_worker PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(prism_worker PUBLIC prism_evaluation PkgConfig::WORKER_HTTPLIB spdlog::spdlog Threads::Threads)

add_executable(prism-worker main.cc)
target_link_libraries(prism-worker PRIVATE prism_worker CLI11::CLI11)
install(TARGETS prism-worker RUNTIME DESTINATION bin)
