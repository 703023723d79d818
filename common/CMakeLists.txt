# The libraries of common/: one folder, one concept, one library (tasks/ and stats/ have their own
# CMakeLists.txt). Dependencies point one way:
#   util <- planning <- nn <- latent <- perf          the model-free core and the Eigen inference engine
#   planning <- contract <- results                    what crosses the server/worker boundary, and the results model
#   tasks <- dataset;  latent + tasks <- policy;  policy + dataset + contract <- evaluation
# None knows HTTP, SQLite or libtorch.

# Status/StatusOr, counter-based random numbers, images, files, progress bars, signals.
add_library(prism_util STATIC util/status.cc util/random.cc util/progress.cc util/file_io.cc util/stop_signal.cc
            util/subprocess.cc)
target_include_directories(prism_util PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(prism_util PUBLIC prism_eigen nlohmann_json::nlohmann_json Threads::Threads)

# The git commit of the build (common/util/build_commit.h), re-read at every build.
set(PRISM_BUILD_COMMIT_CC ${CMAKE_BINARY_DIR}/generated/build_commit.cc)
set(PRISM_BUILD_COMMIT_ARGS -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DOUT=${PRISM_BUILD_COMMIT_CC}
    -P ${CMAKE_CURRENT_SOURCE_DIR}/util/build_commit.cmake)
execute_process(COMMAND ${CMAKE_COMMAND} ${PRISM_BUILD_COMMIT_ARGS})  # so the file exists at configure time
add_custom_target(prism_build_commit_stamp COMMAND ${CMAKE_COMMAND} ${PRISM_BUILD_COMMIT_ARGS}
                  BYPRODUCTS ${PRISM_BUILD_COMMIT_CC} VERBATIM)
target_sources(prism_util PRIVATE ${PRISM_BUILD_COMMIT_CC})
add_dependencies(prism_util prism_build_commit_stamp)

# The planner core: the Planner interface, MPPI and CEM, sampling, PoG fusion, method names, configuration.
add_library(prism_planning STATIC
  planning/planner_config.cc
  planning/method.cc
  planning/gaussian_sampler.cc
  planning/elites.cc
  planning/prior_fusion.cc
  planning/action_scaler.cc
  planning/make_planner.cc
  planning/mppi/mppi_planner.cc
  planning/cem/cem_planner.cc
)
target_link_libraries(prism_planning PUBLIC prism_util)

# The Eigen inference engine: layers, safetensors, the world model, the prior head, model sets.
# libxsmm (Debian's libxsmm-dev ships it static only): the plan loop's small GEMMs, nn/small_gemm.h.
find_path(PRISM_XSMM_INCLUDE libxsmm.h REQUIRED)
find_library(PRISM_XSMM_LIB NAMES libxsmm.a xsmm REQUIRED)
add_library(prism_nn STATIC nn/safetensors.cc nn/layers.cc nn/small_gemm.cc nn/layers_1d.cc nn/conditional_unet1d.cc nn/ddim_sampler.cc nn/diffusion_policy.cc nn/model_io.cc nn/world_model.cc nn/prior_head.cc nn/model_bundle.cc)
target_link_libraries(prism_nn PUBLIC prism_planning prism_contract PRIVATE ${PRISM_XSMM_LIB} ${CMAKE_DL_LIBS} rt m)
target_include_directories(prism_nn PRIVATE ${PRISM_XSMM_INCLUDE})

# Planning in a world model's latent space: the world-model cost and LatentPlanner (one plan call of any method).
add_library(prism_latent STATIC latent/latent_planner.cc)
target_link_libraries(prism_latent PUBLIC prism_nn)

# The FMA peak probe and the plan-call benchmark.
add_library(prism_perf STATIC perf/flops_probe.cc perf/plan_bench.cc)
target_link_libraries(prism_perf PUBLIC prism_latent)

# prism_common: the whole model-free core above, for targets that use all of it (the CLI, tests, benchmarks).
add_library(prism_common INTERFACE)
target_link_libraries(prism_common INTERFACE prism_util prism_planning prism_nn prism_latent prism_perf)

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
target_link_libraries(prism_contract PUBLIC prism_planning OpenSSL::Crypto)

# The one results model: cells, per-seed rates, paired t-test and McNemar (server /results, reports, nightly).
add_library(prism_results STATIC results/outcomes.cc)
target_link_libraries(prism_results PUBLIC prism_contract prism_stats)

# HDF5 episode datasets (read by evaluation and training, written by collection) and the latent cache.
find_package(HDF5 REQUIRED COMPONENTS C)
add_library(prism_dataset STATIC dataset/episode_dataset.cc dataset/collect.cc dataset/latent_cache.cc dataset/dataset_stats.cc)
target_link_libraries(prism_dataset PUBLIC prism_tasks prism_nn hdf5::hdf5)

# Policies over tasks: the latent methods and the oracles behind one Policy interface.
add_library(prism_policy STATIC policy/latent_policy.cc policy/oracle_policy.cc policy/dp_policy.cc)
target_link_libraries(prism_policy PUBLIC prism_latent prism_tasks)

# The evaluation protocol, the episode runner, the world-model probe and the planner's own data.
add_library(prism_evaluation STATIC
  evaluation/protocol.cc
  evaluation/evaluation.cc
  evaluation/world_model_probe.cc
  evaluation/state_readout.cc
  evaluation/distance_probe.cc
  evaluation/planner_data.cc
)
target_link_libraries(prism_evaluation PUBLIC prism_policy prism_contract prism_dataset prism_tasks prism_stats)
