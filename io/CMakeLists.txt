# Files on disk around perception: the frame directory (rgb.png, depth.png, mask.png,
# camera.json), tray.json, gt.json and poses.json, the scoring of poses against ground truth,
# and the training-set formats (VOC, COCO, BOP). Perception itself reads nothing from disk but
# its detector's model.
add_library(traytwin_io
  dataset_bop.cc
  dataset_coco.cc
  dataset_files.cc
  dataset_voc.cc
  datasets.cc
  detection_metrics.cc
  evaluation.cc
  frame_io.cc
  ground_truth_io.cc
  pose_errors.cc
  vsd.cc
  poses_io.cc
  tray_prior_io.cc
)
traytwin_library_interface(io)
target_link_libraries(traytwin_io
  PUBLIC traytwin_perception traytwin_common opencv_core
  PRIVATE opencv_imgproc opencv_imgcodecs)
