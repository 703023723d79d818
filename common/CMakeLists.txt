# prism_common: the planner core, the Eigen inference engine and shared utilities.
# Knows nothing of HTTP, SQLite or libtorch.
add_library(prism_common STATIC
  util/status.cc
  util/random.cc
  util/progress.cc
  util/file_io.cc
  util/stop_signal.cc
  planning/planner_config.cc
  planning/method.cc
  planning/gaussian_sampler.cc
  planning/elites.cc
  planning/prior_fusion.cc
  planning/action_scaler.cc
  planning/mppi/mppi_planner.cc
  planning/cem/cem_planner.cc
  nn/safetensors.cc
  nn/layers.cc
  nn/model_io.cc
  nn/world_model.cc
  nn/prior_head.cc
  policy/latent_planner.cc
  perf/flops_probe.cc
  perf/plan_bench.cc
)
target_include_directories(prism_common PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(prism_common PUBLIC prism_eigen nlohmann_json::nlohmann_json Threads::Threads)
target_compile_definitions(prism_common PUBLIC PRISM_GIT_COMMIT="${PRISM_GIT_COMMIT}")

# The wire contract between server, workers and reports: jobs, episode records, model references and their
# digests, each with one parser that returns a Status. Links no simulator, so the server can use it.
find_package(OpenSSL REQUIRED)
add_library(prism_contract STATIC
  contract/field_reader.cc
  contract/eval_protocol.cc
  contract/model_ref.cc
  contract/job_spec.cc
  contract/episode_record.cc
)
target_link_libraries(prism_contract PUBLIC prism_common OpenSSL::Crypto)

# The one results model: cells, per-seed rates, paired t-test and McNemar (server /results, reports, nightly).
add_library(prism_results STATIC results/outcomes.cc)
target_link_libraries(prism_results PUBLIC prism_contract prism_stats)

# HDF5 episode datasets (read by evaluation and training, written by collection).
find_package(HDF5 REQUIRED COMPONENTS C)
add_library(prism_dataset STATIC dataset/episode_dataset.cc dataset/collect.cc dataset/latent_cache.cc dataset/dataset_stats.cc)
target_link_libraries(prism_dataset PUBLIC prism_tasks hdf5::hdf5)

# Policies over tasks and the evaluation protocol (episode runner).
add_library(prism_evaluation STATIC
  policy/latent_policy.cc
  policy/oracle_policy.cc
  evaluation/protocol.cc
  evaluation/evaluation.cc
  evaluation/world_model_probe.cc
  evaluation/planner_data.cc
)
target_link_libraries(prism_evaluation PUBLIC prism_contract prism_dataset prism_tasks prism_stats)
