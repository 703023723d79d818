# prism_train: libtorch training of the world model and the prior head (training only:
# the server and the worker never link it).
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
add_library(prism_train STATIC
  torch_models.cc
  torch_unet1d.cc
  sigreg.cc
  world_model_trainer.cc
  predictor_trainer.cc
  prior_trainer.cc
  dp_trainer.cc
  line_plot.cc
)
target_link_libraries(prism_train PUBLIC prism_dataset ${TORCH_LIBRARIES} ${OpenCV_LIBS})
target_include_directories(prism_train PUBLIC ${OpenCV_INCLUDE_DIRS})
