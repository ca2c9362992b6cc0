# The traytwin Python module (README, "Python"): build/python/traytwin.cpython-*.so, imported
# with PYTHONPATH=build/python. Built against Debian's interpreter (TRAYTWIN_PYTHON), not
# whichever python3 comes first on PATH.
set(TRAYTWIN_PYTHON /usr/bin/python3 CACHE FILEPATH "The Python interpreter the module is built for")
set(Python_EXECUTABLE ${TRAYTWIN_PYTHON})
set(PYBIND11_FINDPYTHON ON)
find_package(Python COMPONENTS Interpreter Development.Module REQUIRED)
find_package(pybind11 CONFIG REQUIRED)

# NO_EXTRAS: no link-time optimisation or stripping, so the module builds as fast as the
# libraries and keeps their symbols for a debugger
pybind11_add_module(traytwin_python MODULE NO_EXTRAS
  convert.cc
  frame_bindings.cc
  module.cc
  perception_bindings.cc
  run_bindings.cc
  scene_bindings.cc
)
set_target_properties(traytwin_python PROPERTIES OUTPUT_NAME traytwin
                                                 LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/python)
target_include_directories(traytwin_python PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(traytwin_python PRIVATE traytwin_app)
