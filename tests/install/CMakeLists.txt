# A program of another project, built against an installed traytwin (tests/install_check.sh):
# it finds the package, links the perception core and its file formats, and perceives a frame.
cmake_minimum_required(VERSION 3.22)
project(traytwin_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(traytwin 0.1 REQUIRED)
add_executable(perceive_frame perceive_frame.cc)
target_link_libraries(perceive_frame PRIVATE traytwin::perception traytwin::io)
