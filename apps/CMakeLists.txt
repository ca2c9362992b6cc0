add_executable(traytwin
  main.cc
  perceive_command.cc
  render_command.cc
  run_command.cc
  run_results.cc
  scene_commands.cc
)
target_include_directories(traytwin PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(traytwin PRIVATE traytwin_sim traytwin_perception CLI11::CLI11)
