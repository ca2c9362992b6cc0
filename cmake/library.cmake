# What every library of the project declares alike: its include path (the source tree in the
# build, <prefix>/include/traytwin once installed, cmake/install.cmake) and its exported name,
# traytwin::<name> for the target traytwin_<name>, the same name in the build (an alias).
function(traytwin_library_interface name)
  target_include_directories(traytwin_${name} PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>
                                                     $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/traytwin>)
  set_target_properties(traytwin_${name} PROPERTIES EXPORT_NAME ${name})
  add_library(traytwin::${name} ALIAS traytwin_${name})
endfunction()
