#pragma once
// The parts of the traytwin Python module, each adding its classes and functions to it.

#include <pybind11/pybind11.h>

namespace traytwin::python {

void BindErrors(pybind11::module_& m);
void BindScene(pybind11::module_& m);
void BindFrame(pybind11::module_& m);
void BindPerception(pybind11::module_& m);
void BindRuns(pybind11::module_& m);

}  // namespace traytwin::python
