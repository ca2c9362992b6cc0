add_library(traytwin_control
  pick_plan.cc
  scara_model.cc
  trajectory.cc
)
traytwin_library_interface(control)
target_link_libraries(traytwin_control PUBLIC traytwin_common Eigen3::Eigen)
