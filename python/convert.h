#pragma once
// Conversions between the libraries' types and Python's: JSON to dicts and lists, images to
// NumPy arrays and back.

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <string>

namespace traytwin::python {

namespace py = pybind11;

/// dict, list, str, int, float, bool or None.
py::object ToPython(const nlohmann::json& j);

/// A copy of a CV_8UC3, CV_8UC1 or CV_16UC1 image as an H x W x 3 or H x W array.
py::array ImageToArray(const cv::Mat& image);

/// 16-bit depth in units of `depth_scale` metres as H x W float32 metres, NaN where the image
/// holds 0 (no depth).
py::array DepthToMetres(const cv::Mat& depth, double depth_scale);

/// An H x W x 3 uint8 array as CV_8UC3 (a copy). Throws InputError naming `name` for another
/// shape or type, or a size other than `width` x `height`.
cv::Mat RgbFromArray(const py::array& a, int width, int height, const std::string& name);

/// An H x W uint16 array (depth units, or instance ids) as CV_16UC1, or a float array of depth
/// in metres (NaN, 0 or below: no depth) converted to units of `depth_scale`. Throws InputError
/// naming `name` for another shape or type, another size, or a depth the 16-bit image cannot
/// hold.
cv::Mat DepthFromArray(const py::array& a, int width, int height, double depth_scale,
                       const std::string& name);
cv::Mat MaskFromArray(const py::array& a, int width, int height, const std::string& name);

}  // namespace traytwin::python
