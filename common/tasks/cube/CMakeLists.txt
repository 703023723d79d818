# Cube task (placeholder until the task lands).
target_sources(prism_tasks PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/cube_stub.cc)
