# Cube task: MuJoCo 2.2 scene, IK controller, pick-and-place expert, offscreen renderer.
find_package(mujoco REQUIRED)

# The headless GL context for MuJoCo's renderer (see offscreen_gl.h).
#   EGL    Mesa EGL, surfaceless platform (default: no display needed, fastest here)
#   OSMESA Mesa's off-screen library
set(PRISM_GL "EGL" CACHE STRING "GL context for the Cube renderer: EGL or OSMESA")
set_property(CACHE PRISM_GL PROPERTY STRINGS EGL OSMESA)

# The scene is compiled into the binary, so tasks load from any working directory and
# from an installed binary. Editing cube_scene.xml re-runs CMake and regenerates this.
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/cube_scene.xml PRISM_CUBE_SCENE_XML)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cube_scene.xml)
configure_file(cube_scene_xml.cc.in ${CMAKE_CURRENT_BINARY_DIR}/cube_scene_xml.cc @ONLY)

target_sources(prism_tasks PRIVATE
  ${CMAKE_CURRENT_SOURCE_DIR}/cube_model.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/ik.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/offscreen_gl.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/cube_renderer.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/cube_task.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/cube_expert.cc
  ${CMAKE_CURRENT_BINARY_DIR}/cube_scene_xml.cc
)
target_link_libraries(prism_tasks PUBLIC mujoco::mujoco)

if(PRISM_GL STREQUAL "EGL")
  find_package(OpenGL REQUIRED COMPONENTS EGL)
  target_link_libraries(prism_tasks PUBLIC OpenGL::EGL)
  target_compile_definitions(prism_tasks PRIVATE PRISM_GL_EGL)
elseif(PRISM_GL STREQUAL "OSMESA")
  find_path(OSMESA_INCLUDE_DIR GL/osmesa.h REQUIRED)
  find_library(OSMESA_LIBRARY OSMesa REQUIRED)
  target_include_directories(prism_tasks PRIVATE ${OSMESA_INCLUDE_DIR})
  target_link_libraries(prism_tasks PUBLIC ${OSMESA_LIBRARY})
  target_compile_definitions(prism_tasks PRIVATE PRISM_GL_OSMESA)
else()
  message(FATAL_ERROR "PRISM_GL must be EGL or OSMESA, not '${PRISM_GL}'")
endif()
message(STATUS "Cube renderer GL context: ${PRISM_GL}")
