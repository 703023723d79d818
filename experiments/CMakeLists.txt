# The experiment suite on top of the evaluation service: the paper's experiments as sweep files,
# the reproduction report, the nightly regression check, and an embedded server + workers.
add_library(prism_experiments STATIC
  experiment_file.cc
  sweep_client.cc
  sweep_runner.cc
  local_cluster.cc
  svg_plot.cc
  provenance.cc
  latency.cc
  reproduction_report.cc
  nightly.cc
)
target_include_directories(prism_experiments PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(prism_experiments PUBLIC prism_results prism_server prism_worker prism_stats prism_common)
