# One line per test program; every TEST in it becomes a ctest test (gtest_discover_tests).
# LINKS names the project's libraries it tests (default: all of them, the simulator included);
# the unit tests of common, control, perception and io link theirs alone, so that they build and
# run without MuJoCo or OpenGL.
function(traytwin_test name)
  cmake_parse_arguments(T "" "" "SOURCES;LABELS;ENV_VARIANTS;LINKS" ${ARGN})
  if(NOT T_LINKS)
    set(T_LINKS traytwin_sim traytwin_io traytwin_perception traytwin_control)
  endif()
  add_executable(${name} ${T_SOURCES})
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
  target_compile_definitions(${name} PRIVATE TRAYTWIN_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                             TRAYTWIN_BINARY="$<TARGET_FILE:traytwin>")
  target_link_libraries(${name} PRIVATE ${T_LINKS}
                                        GTest::gtest GTest::gmock GTest::gtest_main opencv_imgproc opencv_imgcodecs)
  if(T_ENV_VARIANTS)
    # the same tests once per environment, e.g. once per OpenGL backend
    foreach(variant ${T_ENV_VARIANTS})
      string(REPLACE "=" ";" kv ${variant})
      list(GET kv 1 value)
      gtest_discover_tests(${name} TEST_PREFIX "${value}." DISCOVERY_TIMEOUT 60
                           PROPERTIES ENVIRONMENT "${variant}" LABELS "${T_LABELS}")
    endforeach()
  else()
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS "${T_LABELS}")
  endif()
endfunction()

traytwin_test(common_test SOURCES common/yaml_fields_test.cc common/field_check_test.cc common/rng_test.cc
                          common/mesh_test.cc
              LINKS traytwin_common LABELS unit)
traytwin_test(control_test SOURCES control/scara_model_test.cc control/trajectory_test.cc
                           control/pick_plan_test.cc LINKS traytwin_control LABELS unit)
traytwin_test(perception_test SOURCES perception/geometry_test.cc perception/grasp_candidates_test.cc
              perception/cell_thresholds_test.cc perception/window_blend_test.cc perception/options_test.cc
              LINKS traytwin_perception LABELS unit)
traytwin_test(io_test SOURCES io/frame_test.cc io/grasp_evaluation_test.cc io/datasets_test.cc
              io/pose_errors_test.cc io/bop_model_test.cc io/vsd_test.cc
              LINKS traytwin_io LABELS unit)
traytwin_test(perception_pipeline_test SOURCES perception/pipeline_test.cc LABELS perception)
# the pipeline on the committed fixture frame, without the simulator
traytwin_test(perception_frame_test SOURCES perception/pipeline_fixture_test.cc
              perception/tray_localisation_fixture_test.cc LINKS traytwin_io LABELS perception)
traytwin_test(tray_localisation_test SOURCES perception/tray_localisation_test.cc LABELS perception)
traytwin_test(scene_test SOURCES sim/scene_test.cc sim/tilt_geometry_test.cc sim/calibration_test.cc
                         sim/cell_limits_test.cc LABELS unit)
traytwin_test(physics_test SOURCES sim/settle_test.cc sim/mjcf_test.cc sim/pick_test.cc LABELS sim)
traytwin_test(sensor_test SOURCES sim/depth_sensor_test.cc sim/stereo_depth_test.cc LABELS unit)
traytwin_test(stereo_test SOURCES sim/stereo_bench_test.cc LABELS render)
traytwin_test(render_test SOURCES sim/render_test.cc LABELS render
              ENV_VARIANTS TRAYTWIN_GL=egl TRAYTWIN_GL=osmesa)
traytwin_test(cli_test SOURCES apps/cli_test.cc LABELS cli)
add_dependencies(cli_test traytwin)
traytwin_test(detector_test SOURCES apps/detector_test.cc LABELS detector)
add_dependencies(detector_test traytwin)
traytwin_test(campaign_test SOURCES apps/campaign_test.cc apps/campaign_sweep_test.cc LABELS campaign)
add_dependencies(campaign_test traytwin)
target_link_libraries(campaign_test PRIVATE GTest::gmock)
traytwin_test(exit_code_test SOURCES apps/exit_code_test.cc LABELS cli)
add_dependencies(exit_code_test traytwin)
target_link_libraries(exit_code_test PRIVATE GTest::gmock)
traytwin_test(grasp_test SOURCES sim/grasp_test.cc LABELS grasp)
target_link_libraries(grasp_test PRIVATE opencv_videoio)
traytwin_test(robustness_test SOURCES sim/robustness_test.cc LABELS robustness)
traytwin_test(range_corners_test SOURCES sim/range_corners_test.cc sim/range_corners_exceptions.cc
              LABELS corners)

# The core's unit tests load nothing of the simulator (their ELF NEEDED entries); render_test,
# which does, shows that the check can tell (cmake/layering.cmake checks the link lines).
add_test(NAME Layering.CoreUnitTestsLoadNoSimulatorLibrary
         COMMAND ${PROJECT_SOURCE_DIR}/tests/link_check.sh $<TARGET_FILE:common_test> $<TARGET_FILE:control_test>
                 $<TARGET_FILE:perception_test> $<TARGET_FILE:io_test>
                 $<TARGET_FILE:perception_frame_test> --simulator $<TARGET_FILE:render_test>)
set_tests_properties(Layering.CoreUnitTestsLoadNoSimulatorLibrary PROPERTIES LABELS unit)

# Every C++ file follows .clang-format.
add_test(NAME Format.EveryCppFileFollowsClangFormat COMMAND ${PROJECT_SOURCE_DIR}/tests/format_check.sh ${PROJECT_SOURCE_DIR})
set_tests_properties(Format.EveryCppFileFollowsClangFormat PROPERTIES LABELS unit)

# The committed fixture frames (tests/fixtures/) are what `traytwin render` makes today.
add_test(NAME Fixtures.MatchWhatTheSimulatorRenders
         COMMAND ${PROJECT_SOURCE_DIR}/tests/fixture_check.sh $<TARGET_FILE:traytwin> ${PROJECT_SOURCE_DIR}
                 ${CMAKE_CURRENT_BINARY_DIR}/fixture_check)
set_tests_properties(Fixtures.MatchWhatTheSimulatorRenders PROPERTIES LABELS render)

# cmake --install, the installed tool, and a program of another project built against the
# package (find_package(traytwin)) perceiving a fixture frame. Not in the sanitizer build: its
# instrumented libraries need the consumer built with the same flags, and the check is of the
# package, which the Release suite covers.
if(NOT TRAYTWIN_SANITIZE AND NOT TRAYTWIN_BUILD_FUZZ)
  add_test(NAME Install.PackageBuildsAConsumerThatPerceivesAFixture
           COMMAND ${PROJECT_SOURCE_DIR}/tests/install_check.sh ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR}
                   ${CMAKE_CURRENT_BINARY_DIR}/install_check)
  set_tests_properties(Install.PackageBuildsAConsumerThatPerceivesAFixture PROPERTIES LABELS install)
  # The Python module (tests/python), with pytest on the interpreter the module was built for,
  # one ctest test per file. Not in the sanitizer build either: an instrumented module cannot
  # load into an uninstrumented interpreter.
  if(TARGET traytwin_python)
    foreach(file scene frame perceive_eval render run_campaign)
      add_test(NAME Python.${file}
               COMMAND ${TRAYTWIN_PYTHON} -m pytest -q -p no:cacheprovider
                       ${PROJECT_SOURCE_DIR}/tests/python/test_${file}.py)
      set_tests_properties(Python.${file} PROPERTIES LABELS python ENVIRONMENT
        "PYTHONPATH=$<TARGET_FILE_DIR:traytwin_python>;PYTHONDONTWRITEBYTECODE=1;TRAYTWIN_BINARY=$<TARGET_FILE:traytwin>;TRAYTWIN_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
    endforeach()
  endif()
endif()

# The exported MJCF in stock MuJoCo: stock_mujoco_step links MuJoCo alone (no traytwin code, so
# none of its run-time collision patches) and steps each scene's exported file 10 s from its
# `settled` keyframe; every part must stay within 0.5 mm and 0.5 degrees. One seed a scene here
# (about 10-20 s each); scripts/stock_mujoco_check.sh runs seeds 1 to 5.
add_executable(stock_mujoco_step sim/stock_mujoco_step.cc)
target_link_libraries(stock_mujoco_step PRIVATE mujoco::mujoco)
file(GLOB stock_scenes RELATIVE ${PROJECT_SOURCE_DIR}/scenes ${PROJECT_SOURCE_DIR}/scenes/*.yaml)
foreach(scene ${stock_scenes})
  string(REPLACE ".yaml" "" name ${scene})
  add_test(NAME StockMujoco.${name}.PartsStayInTheirHolesFor10s
           COMMAND ${PROJECT_SOURCE_DIR}/scripts/stock_mujoco_check.sh --build ${PROJECT_BINARY_DIR}
                   --seeds 1 scenes/${scene})
  set_tests_properties(StockMujoco.${name}.PartsStayInTheirHolesFor10s PROPERTIES LABELS sim)
endforeach()
# bad input is named, not a crash or MuJoCo's "Press Enter"
add_test(NAME StockMujoco.StepperNamesAFileThatDoesNotLoad
         COMMAND stock_mujoco_step ${PROJECT_SOURCE_DIR}/scenes/default.yaml)
set_tests_properties(StockMujoco.StepperNamesAFileThatDoesNotLoad PROPERTIES LABELS sim
                     PASS_REGULAR_EXPRESSION "default.yaml: does not load: XML parse error")
# report.html of a campaign with filmed failures, loaded in headless Chromium (Debian's
# chromium): no console error, every image and video resolves, and the check fails when a crop
# or a video is broken. Not in the sanitizer build: what it checks is the page in a browser;
# the report code it runs is run there by the campaign tests (every run writes report.html).
if(NOT TRAYTWIN_SANITIZE AND NOT TRAYTWIN_BUILD_FUZZ)
  add_test(NAME Browser.ReportHtmlLoadsWithEveryImageAndVideo
           COMMAND ${PROJECT_SOURCE_DIR}/tests/report_html_check.sh $<TARGET_FILE:traytwin> ${PROJECT_SOURCE_DIR}
                   ${CMAKE_CURRENT_BINARY_DIR}/report_html_check)
  set_tests_properties(Browser.ReportHtmlLoadsWithEveryImageAndVideo PROPERTIES LABELS browser)
endif()
