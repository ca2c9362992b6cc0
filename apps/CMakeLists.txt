# What the command line and the Python module (python/) share: the scene flags, perception and
# its scoring on a frame, the results of a tray run and the records of a campaign.
add_library(traytwin_app STATIC
  campaign_records.cc
  frame_tasks.cc
  run_results.cc
  scene_commands.cc
)
target_include_directories(traytwin_app PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(traytwin_app PUBLIC traytwin_sim traytwin_perception traytwin_io)

add_executable(traytwin
  campaign.cc
  campaign_run.cc
  campaign_worker.cc
  campaign_commands.cc
  dataset_command.cc
  main.cc
  perceive_command.cc
  render_command.cc
  report.cc
  report_cells.cc
  report_gallery.cc
  report_html.cc
  run_command.cc
  sensor_report_command.cc
)
target_include_directories(traytwin PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(traytwin PRIVATE traytwin_app traytwin_sim traytwin_perception traytwin_io CLI11::CLI11)
target_link_libraries(traytwin PRIVATE yaml-cpp)
target_compile_definitions(traytwin PRIVATE TRAYTWIN_VERSION="${PROJECT_VERSION}")
