add_library(traytwin_perception
  camera.cc
  cell_thresholds.cc
  coarse_pose.cc
  depth_to_cloud.cc
  detector.cc
  frame.cc
  grasp.cc
  hole_volumes.cc
  icp.cc
  icp_terms.cc
  kd_tree.cc
  model_cloud.cc
  onnx_detector.cc
  options.cc
  pipeline.cc
  pipeline_checks.cc
  pipeline_fit.cc
  segmentation.cc
  shape_fit.cc
  silhouette.cc
  tray_edge_search.cc
  tray_grid_search.cc
  tray_localisation.cc
  tray_pose_fit.cc
  tray_top_plane.cc
  window_blend.cc
)
target_include_directories(traytwin_perception PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>
                                            $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/traytwin>)
set_target_properties(traytwin_perception PROPERTIES EXPORT_NAME perception)
add_library(traytwin::perception ALIAS traytwin_perception)
target_link_libraries(traytwin_perception
  PUBLIC traytwin_common Eigen3::Eigen opencv_core
  PRIVATE opencv_imgproc opencv_dnn)
