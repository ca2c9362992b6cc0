add_library(traytwin_perception
  camera.cc
  depth_to_cloud.cc
  frame.cc
  ground_truth.cc
  json_io.cc
  tray_prior.cc
)
target_include_directories(traytwin_perception PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(traytwin_perception
  PUBLIC traytwin_common Eigen3::Eigen opencv_core nlohmann_json::nlohmann_json
  PRIVATE opencv_imgproc opencv_imgcodecs)
