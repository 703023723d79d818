# The Eigen inference engine: layers against naive loops, safetensors, the world model and prior head.
add_executable(prism_nn_tests
  layers_test.cc
  layers_1d_test.cc
  conditional_unet1d_test.cc
  ddim_sampler_test.cc
  safetensors_test.cc
  models_test.cc
  small_gemm_test.cc
)
target_link_libraries(prism_nn_tests PRIVATE prism_nn GTest::gtest_main)
gtest_discover_tests(prism_nn_tests DISCOVERY_TIMEOUT 60)
