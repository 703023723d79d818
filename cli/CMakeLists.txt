add_executable(prism main.cc demo_command.cc bench_command.cc collect_command.cc eval_command.cc probe_command.cc planner_data_command.cc data_info_command.cc distance_probe_command.cc models_digest_command.cc planner_flags.cc reproduce_command.cc nightly_command.cc
  toy_problem.cc)
target_link_libraries(prism PRIVATE prism_common prism_evaluation prism_experiments CLI11::CLI11)
if(PRISM_WITH_TRAINING)
  target_sources(prism PRIVATE train_command.cc)
  target_link_libraries(prism PRIVATE prism_train)
  target_compile_definitions(prism PRIVATE PRISM_WITH_TRAINING)
endif()
