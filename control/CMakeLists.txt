add_library(traytwin_control
  pick_plan.cc
  scara_model.cc
  trajectory.cc
)
target_include_directories(traytwin_control PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(traytwin_control PUBLIC traytwin_common Eigen3::Eigen)
