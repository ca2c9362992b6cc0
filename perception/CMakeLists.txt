add_library(traytwin_perception
  camera.cc
  cell_thresholds.cc
  coarse_pose.cc
  datasets.cc
  detection_metrics.cc
  depth_to_cloud.cc
  evaluation.cc
  detector.cc
  frame.cc
  grasp.cc
  hole_volumes.cc
  ground_truth.cc
  icp.cc
  json_io.cc
  json_reader.cc
  kd_tree.cc
  model_cloud.cc
  onnx_detector.cc
  options.cc
  pipeline.cc
  pipeline_fit.cc
  poses_io.cc
  segmentation.cc
  shape_fit.cc
  silhouette.cc
  tray_edge_search.cc
  tray_grid_search.cc
  tray_localisation.cc
  tray_pose_fit.cc
  tray_prior.cc
  tray_top_plane.cc
  window_blend.cc
)
target_include_directories(traytwin_perception PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(traytwin_perception
  PUBLIC traytwin_common Eigen3::Eigen opencv_core nlohmann_json::nlohmann_json
  PRIVATE opencv_imgproc opencv_imgcodecs opencv_dnn)
