# PushT task: Box2D physics, OpenCV rendering, a scripted push expert.
find_package(box2d REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgproc)
target_sources(prism_tasks PRIVATE
  ${CMAKE_CURRENT_SOURCE_DIR}/pusht_geometry.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/pusht_physics.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/pusht_task.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/pusht_renderer.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/pusht_expert.cc
)
target_link_libraries(prism_tasks PUBLIC box2d::box2d ${OpenCV_LIBS})
