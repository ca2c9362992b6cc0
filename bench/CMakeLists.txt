add_executable(traytwin_bench sim_bench.cc)
target_include_directories(traytwin_bench PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(traytwin_bench PRIVATE TRAYTWIN_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(traytwin_bench PRIVATE traytwin_sim benchmark::benchmark)

# the tray's pose over a range of cells, frames rendered in-process
add_executable(traytwin_tray_bench tray_bench.cc)
target_include_directories(traytwin_tray_bench PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(traytwin_tray_bench PRIVATE TRAYTWIN_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(traytwin_tray_bench PRIVATE traytwin_sim)

# perception against a PCL baseline; PCL is only needed here, and only in pcl_baseline.cc
find_package(PCL 1.10 QUIET COMPONENTS common search kdtree sample_consensus segmentation registration)
if(PCL_FOUND)
  add_executable(traytwin_perception_bench perception_bench.cc pcl_baseline.cc)
  target_include_directories(traytwin_perception_bench PRIVATE ${PROJECT_SOURCE_DIR})
  target_include_directories(traytwin_perception_bench SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
  target_compile_definitions(traytwin_perception_bench PRIVATE TRAYTWIN_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  # templates compiled here, without OpenMP: Debian's precompiled PCL opens an OpenMP region
  # per nearest-neighbour query, 8x slower on clouds this small
  set_source_files_properties(pcl_baseline.cc PROPERTIES COMPILE_DEFINITIONS PCL_NO_PRECOMPILE)
  # GCC 12 warns inside Eigen's float kernels as PCL's templates instantiate them
  # (maybe-uninitialized, array-bounds, use-after-free): third-party code, not an error here
  set_source_files_properties(pcl_baseline.cc PROPERTIES COMPILE_OPTIONS -Wno-error)
  target_link_libraries(traytwin_perception_bench PRIVATE traytwin_sim ${PCL_LIBRARIES})
else()
  message(STATUS "PCL not found: traytwin_perception_bench (the PCL baseline) is not built")
endif()

# planning one pick, and the share its input checks take
add_executable(traytwin_control_bench control_bench.cc)
target_link_libraries(traytwin_control_bench PRIVATE traytwin_control benchmark::benchmark)
