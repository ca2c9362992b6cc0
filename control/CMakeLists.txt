add_library(traytwin_control
  scara_model.cc
)
target_include_directories(traytwin_control PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(traytwin_control PUBLIC Eigen3::Eigen)
