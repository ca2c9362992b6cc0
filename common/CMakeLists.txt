add_library(traytwin_common
  assets.cc
  errors.cc
  field_check.cc
  gripper_shape.cc
  input_checks.cc
  lean.cc
  mesh.cc
  output_file.cc
  rng.cc
  yaml_document.cc
  yaml_fields.cc
  yaml_override.cc
  yaml_units.cc
)
target_include_directories(traytwin_common PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_definitions(traytwin_common PRIVATE
  TRAYTWIN_SOURCE_ASSETS_DIR="${PROJECT_SOURCE_DIR}/assets")
target_link_libraries(traytwin_common PUBLIC Eigen3::Eigen PRIVATE yaml-cpp)
