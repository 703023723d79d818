# prism-server and its library. Knows nothing of the world model, MuJoCo or Box2D: it
# links prism_contract (and through it the planner core's names and config, never nn, tasks or simulators) for the wire contract.
find_package(PkgConfig REQUIRED)
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
find_package(SQLite3 REQUIRED)
find_package(OpenSSL REQUIRED)

# Embed migrations/*.sql into the binary, so an installed server finds them.
file(GLOB PRISM_MIGRATION_FILES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/migrations/*.sql)
list(SORT PRISM_MIGRATION_FILES)
set(PRISM_MIGRATION_ENTRIES "")
foreach(f IN LISTS PRISM_MIGRATION_FILES)
  get_filename_component(name ${f} NAME)
  if(NOT name MATCHES "^([0-9]+)_[A-Za-z0-9_]+\\.sql$")
    message(FATAL_ERROR "migration file ${name}: name it NNNN_description.sql")
  endif()
  math(EXPR version "${CMAKE_MATCH_1}")
  file(READ ${f} sql)
  string(APPEND PRISM_MIGRATION_ENTRIES "      {${version}, \"${name}\", R\"prism_sql(${sql})prism_sql\"},\n")
endforeach()
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${PRISM_MIGRATION_FILES})
configure_file(embedded_migrations.cc.in ${CMAKE_CURRENT_BINARY_DIR}/embedded_migrations.cc @ONLY)

add_library(prism_server STATIC
  sqlite_db.cc
  migrations.cc
  ${CMAKE_CURRENT_BINARY_DIR}/embedded_migrations.cc
  sweep_spec.cc
  job_store.cc
  results.cc
  problem.cc
  auth.cc
  metrics.cc
  dashboard.cc
  http_api.cc
  server.cc
)
target_include_directories(prism_server PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(prism_server PUBLIC prism_contract prism_results prism_stats PkgConfig::HTTPLIB SQLite::SQLite3
                      OpenSSL::Crypto spdlog::spdlog nlohmann_json::nlohmann_json Threads::Threads)

add_executable(prism-server main.cc)
target_link_libraries(prism-server PRIVATE prism_server CLI11::CLI11)
install(TARGETS prism-server RUNTIME DESTINATION bin)
