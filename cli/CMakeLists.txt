add_executable(prism main.cc demo_command.cc bench_command.cc collect_command.cc eval_command.cc toy_problem.cc)
target_link_libraries(prism PRIVATE prism_common prism_evaluation CLI11::CLI11)
