// The traytwin Python module: scenes, rendering, perception, evaluation, tray runs and
// campaign results (README, "Python").

#include <pybind11/pybind11.h>

#include "common/errors.h"
#include "python/bindings.h"

namespace traytwin::python {

namespace py = pybind11;

void BindErrors(py::module_& m) {
  // InputError: bad input (a ValueError) with the file, line and key it names; IoError: a failed
  // file operation (an OSError) with its path
  static py::handle input_error =
      py::exception<InputError>(m, "InputError", PyExc_ValueError).release();
  static py::handle io_error = py::exception<IoError>(m, "IoError", PyExc_OSError).release();
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const InputError& e) {
      py::object error = input_error(e.what());
      error.attr("file") = e.file();
      error.attr("line") = e.line();
      error.attr("key") = e.key();
      PyErr_SetObject(input_error.ptr(), error.ptr());
    } catch (const IoError& e) {
      py::object error = io_error(e.what());
      error.attr("path") = e.path();
      PyErr_SetObject(io_error.ptr(), error.ptr());
    }
  });
}

}  // namespace traytwin::python

PYBIND11_MODULE(traytwin, m) {
  m.doc() = "traytwin: a digital twin of a vision-guided SCARA cell picking parts from a tray";
  traytwin::python::BindErrors(m);
  traytwin::python::BindScene(m);
  traytwin::python::BindFrame(m);
  traytwin::python::BindPerception(m);
  traytwin::python::BindRuns(m);
}
