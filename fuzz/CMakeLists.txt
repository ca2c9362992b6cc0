# Fuzz targets, one per input format. With TRAYTWIN_BUILD_FUZZ (clang) each is a libFuzzer
# program (scripts/fuzz.sh runs them) and the test replays its seed corpus, corpus/<target>/,
# through libFuzzer (-runs=0); in the normal build the same entry point is linked with
# corpus_driver.cc, which replays the corpus itself. Either way a ctest test, label fuzz.
add_custom_target(fuzz_targets)
add_library(traytwin_fuzz_input STATIC fuzz_input.cc)
target_include_directories(traytwin_fuzz_input PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(traytwin_fuzz_input PUBLIC traytwin_common)

# the apps' sources that read campaign results, for the results and report targets
add_library(traytwin_fuzz_campaign STATIC
  ${PROJECT_SOURCE_DIR}/apps/campaign.cc ${PROJECT_SOURCE_DIR}/apps/campaign_records.cc
  ${PROJECT_SOURCE_DIR}/apps/run_results.cc
  ${PROJECT_SOURCE_DIR}/apps/report.cc ${PROJECT_SOURCE_DIR}/apps/report_cells.cc
  ${PROJECT_SOURCE_DIR}/apps/report_gallery.cc ${PROJECT_SOURCE_DIR}/apps/report_html.cc)
target_include_directories(traytwin_fuzz_campaign PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(traytwin_fuzz_campaign PUBLIC traytwin_sim)

function(traytwin_fuzz name)
  cmake_parse_arguments(F "" "" "LIBS" ${ARGN})
  add_executable(fuzz_${name} ${name}_fuzz.cc)
  target_compile_definitions(fuzz_${name} PRIVATE TRAYTWIN_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  target_link_libraries(fuzz_${name} PRIVATE traytwin_fuzz_input ${F_LIBS})
  add_dependencies(fuzz_targets fuzz_${name})
  if(TRAYTWIN_BUILD_FUZZ)
    target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
    set(replay fuzz_${name} -runs=0 ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name})
  else()
    target_sources(fuzz_${name} PRIVATE corpus_driver.cc)
    set(replay fuzz_${name} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name})
  endif()
  if(TRAYTWIN_BUILD_TESTS)
    add_test(NAME fuzz.${name} COMMAND ${replay})
    set_tests_properties(fuzz.${name} PROPERTIES LABELS fuzz)
  endif()
endfunction()

traytwin_fuzz(scene_yaml LIBS traytwin_sim)
traytwin_fuzz(camera_json LIBS traytwin_io)
traytwin_fuzz(tray_json LIBS traytwin_io)
traytwin_fuzz(gt_json LIBS traytwin_io)
traytwin_fuzz(poses_json LIBS traytwin_io)
traytwin_fuzz(png LIBS traytwin_io opencv_imgcodecs)
traytwin_fuzz(mesh LIBS traytwin_common)
traytwin_fuzz(results LIBS traytwin_fuzz_campaign)
traytwin_fuzz(report LIBS traytwin_fuzz_campaign)
