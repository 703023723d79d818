# prism_tasks: the task interface, the registry and one folder per task.
# Each task folder's CMakeLists.txt adds its sources and dependencies to prism_tasks.
add_library(prism_tasks STATIC registry.cc)
target_link_libraries(prism_tasks PUBLIC prism_util)
add_subdirectory(pusht)
add_subdirectory(cube)
