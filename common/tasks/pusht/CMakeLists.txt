# PushT task (placeholder until the task lands).
target_sources(prism_tasks PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/pusht_stub.cc)
