add_executable(prism main.cc demo_command.cc bench_command.cc toy_problem.cc)
target_link_libraries(prism PRIVATE prism_common CLI11::CLI11)
