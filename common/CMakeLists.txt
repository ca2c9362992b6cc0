add_library(traytwin_common
  assets.cc
  errors.cc
  field_check.cc
  gripper_shape.cc
  input_checks.cc
  json_io.cc
  json_reader.cc
  lean.cc
  mesh.cc
  output_file.cc
  rng.cc
  yaml_document.cc
  yaml_fields.cc
  yaml_override.cc
  yaml_units.cc
)
traytwin_library_interface(common)
target_compile_definitions(traytwin_common PRIVATE
  TRAYTWIN_SOURCE_ASSETS_DIR="${PROJECT_SOURCE_DIR}/assets"
  TRAYTWIN_SOURCE_SCRIPTS_DIR="${PROJECT_SOURCE_DIR}/scripts")
target_link_libraries(traytwin_common PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json PRIVATE yaml-cpp)
