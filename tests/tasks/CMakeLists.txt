add_subdirectory(pusht)
add_subdirectory(cube)
