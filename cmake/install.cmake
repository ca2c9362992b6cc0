# cmake --install: the tool, the libraries with their headers and an exported CMake package, and
# the files the tool and the libraries read at run time.
#
#   <prefix>/bin/traytwin
#   <prefix>/lib/libtraytwin_{common,control,perception,io,sim}.a
#   <prefix>/include/traytwin/{common,control,perception,io,sim}/*.h
#   <prefix>/lib/cmake/traytwin/        traytwinConfig.cmake and the exported targets
#   <prefix>/share/traytwin/assets/     part meshes, the trained detector
#   <prefix>/share/traytwin/scenes/     the example scenes and sweeps
#   <prefix>/share/traytwin/scripts/    the report's plots and its browser check, mesh
#                                       generation, detector training, the depth model's fit
#
# A program of another project links them with
#   find_package(traytwin REQUIRED)
#   target_link_libraries(cell PRIVATE traytwin::perception traytwin::io)
# (traytwin::common, traytwin::control and traytwin::sim likewise). The installed tool finds
# its assets and scripts under its own prefix (common/assets.h), never in the source tree.
include(CMakePackageConfigHelpers)

set(TRAYTWIN_LIBRARIES traytwin_common traytwin_control traytwin_perception traytwin_io traytwin_sim)
install(TARGETS traytwin ${TRAYTWIN_LIBRARIES}
        EXPORT traytwinTargets
        RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR}
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
foreach(dir common control perception io sim)
  install(DIRECTORY ${dir}/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/traytwin/${dir}
          FILES_MATCHING PATTERN "*.h")
endforeach()

set(TRAYTWIN_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/traytwin)
install(EXPORT traytwinTargets NAMESPACE traytwin:: DESTINATION ${TRAYTWIN_CMAKE_DIR})
configure_package_config_file(cmake/traytwinConfig.cmake.in
                              ${CMAKE_CURRENT_BINARY_DIR}/traytwinConfig.cmake
                              INSTALL_DESTINATION ${TRAYTWIN_CMAKE_DIR})
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/traytwinConfigVersion.cmake
                                 COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/traytwinConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/traytwinConfigVersion.cmake
        DESTINATION ${TRAYTWIN_CMAKE_DIR})

set(TRAYTWIN_DATA_DIR ${CMAKE_INSTALL_DATADIR}/traytwin)
install(DIRECTORY assets/ DESTINATION ${TRAYTWIN_DATA_DIR}/assets)
install(DIRECTORY scenes/ DESTINATION ${TRAYTWIN_DATA_DIR}/scenes)
install(PROGRAMS scripts/plot_report.py scripts/check_report_html.py scripts/make_part_mesh.py
                 scripts/train_detector.py scripts/fit_depth_model.py
        DESTINATION ${TRAYTWIN_DATA_DIR}/scripts)
