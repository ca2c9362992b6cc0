add_library(traytwin_sim
  capture.cc
  cell.cc
  cell_limits.cc
  contact_filter.cc
  depth_sensor.cc
  geometric_scorer.cc
  gl_context.cc
  layout.cc
  mjcf_builder.cc
  mujoco_runtime.cc
  pad_contact.cc
  perception_limits.cc
  part_geometry.cc
  pick.cc
  pick_failure.cc
  pick_model.cc
  pick_video.cc
  plane_cylinder.cc
  renderer.cc
  scene.cc
  scene_checks.cc
  sensor_bench.cc
  settle.cc
  stereo_depth.cc
  stereo_match.cc
  tilt_geometry.cc
  tray_run.cc
  tray_mesh.cc
)
target_include_directories(traytwin_sim PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>
                                            $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/traytwin>)
set_target_properties(traytwin_sim PROPERTIES EXPORT_NAME sim)
add_library(traytwin::sim ALIAS traytwin_sim)
target_link_libraries(traytwin_sim
  PUBLIC traytwin_common traytwin_perception traytwin_io traytwin_control mujoco::mujoco Eigen3::Eigen
  PRIVATE opencv_core opencv_imgproc opencv_imgcodecs opencv_videoio opencv_calib3d ${CMAKE_DL_LIBS})
