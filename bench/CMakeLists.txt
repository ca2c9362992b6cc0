add_executable(traytwin_bench sim_bench.cc)
target_include_directories(traytwin_bench PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(traytwin_bench PRIVATE TRAYTWIN_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(traytwin_bench PRIVATE traytwin_sim benchmark::benchmark)
