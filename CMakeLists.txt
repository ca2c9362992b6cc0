cmake_minimum_required(VERSION 3.22)
# C is declared because VTK's CMake config (pulled in by PCL in later stages) needs MPI for C.
project(traytwin VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
# the static libraries also go into the Python module (python/), a shared object
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
include(GNUInstallDirs)

option(TRAYTWIN_BUILD_TESTS "Build the GoogleTest suite" ON)
option(TRAYTWIN_BUILD_BENCH "Build the Google Benchmark programs" ON)
# python/: the pybind11 module, `import traytwin` with PYTHONPATH=build/python
option(TRAYTWIN_BUILD_PYTHON "Build the Python module" ON)
# scripts/sanitize.sh: the tool and the tests with AddressSanitizer (leaks included) and
# UndefinedBehaviorSanitizer, any report fatal
option(TRAYTWIN_SANITIZE "Build with -fsanitize=address,undefined" OFF)
# scripts/sanitize.sh and scripts/fuzz.sh (clang): the libFuzzer targets of fuzz/ as well; every
# library is instrumented for coverage (-fsanitize=fuzzer-no-link), the tool and the tests too
option(TRAYTWIN_BUILD_FUZZ "Build the libFuzzer targets (clang; implies the sanitizers)" OFF)

add_compile_options(-Wall -Wextra -Wno-unused-parameter)
# scripts/test.sh, and so CI, builds with warnings as errors
option(TRAYTWIN_WERROR "Treat compiler warnings as errors" OFF)
if(TRAYTWIN_WERROR)
  add_compile_options(-Werror)
endif()
if(TRAYTWIN_SANITIZE OR TRAYTWIN_BUILD_FUZZ)
  set(sanitizers -fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  if(TRAYTWIN_BUILD_FUZZ)
    if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
      message(FATAL_ERROR "TRAYTWIN_BUILD_FUZZ needs clang (-DCMAKE_CXX_COMPILER=clang++)")
    endif()
    # coverage for libFuzzer in every library; the targets link -fsanitize=fuzzer
    list(APPEND sanitizers -fsanitize=fuzzer-no-link)
  endif()
  add_compile_options(${sanitizers})
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs videoio dnn)
find_package(mujoco REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Threads REQUIRED)

include(cmake/library.cmake)
add_subdirectory(common)
add_subdirectory(control)
add_subdirectory(perception)
add_subdirectory(io)
add_subdirectory(sim)
add_subdirectory(apps)
# not with the sanitizers: an instrumented module cannot load into an uninstrumented interpreter
if(TRAYTWIN_BUILD_PYTHON AND NOT TRAYTWIN_SANITIZE AND NOT TRAYTWIN_BUILD_FUZZ)
  add_subdirectory(python)
endif()

include(cmake/layering.cmake)
include(cmake/install.cmake)
foreach(core traytwin_common traytwin_control traytwin_perception traytwin_io)
  traytwin_forbid_simulator(${core})
endforeach()

if(TRAYTWIN_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  add_subdirectory(tests)
endif()
if(TRAYTWIN_BUILD_TESTS OR TRAYTWIN_BUILD_FUZZ)
  # the fuzz targets; with the tests, their corpora replayed as tests
  add_subdirectory(fuzz)
endif()
if(TRAYTWIN_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
