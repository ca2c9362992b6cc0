add_library(traytwin_control
  pick_plan.cc
  scara_model.cc
  trajectory.cc
)
target_include_directories(traytwin_control PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>
                                            $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/traytwin>)
set_target_properties(traytwin_control PROPERTIES EXPORT_NAME control)
add_library(traytwin::control ALIAS traytwin_control)
target_link_libraries(traytwin_control PUBLIC traytwin_common Eigen3::Eigen)
