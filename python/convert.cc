#include "python/convert.h"

#include <cmath>
#include <cstring>

#include "common/errors.h"

namespace traytwin::python {

py::object ToPython(const nlohmann::json& j) {
  switch (j.type()) {
    case nlohmann::json::value_t::object: {
      py::dict d;
      for (const auto& [key, value] : j.items()) d[py::str(key)] = ToPython(value);
      return std::move(d);
    }
    case nlohmann::json::value_t::array: {
      py::list l;
      for (const auto& value : j) l.append(ToPython(value));
      return std::move(l);
    }
    case nlohmann::json::value_t::string:
      return py::str(j.get<std::string>());
    case nlohmann::json::value_t::boolean:
      return py::bool_(j.get<bool>());
    case nlohmann::json::value_t::number_integer:
      return py::int_(j.get<int64_t>());
    case nlohmann::json::value_t::number_unsigned:
      return py::int_(j.get<uint64_t>());
    case nlohmann::json::value_t::number_float:
      return py::float_(j.get<double>());
    default:
      return py::none();
  }
}

namespace {

template <typename T>
py::array CopyOut(const cv::Mat& image, int channels) {
  std::vector<py::ssize_t> shape{image.rows, image.cols};
  if (channels > 1) shape.push_back(channels);
  py::array_t<T> a(shape);
  const size_t row_bytes = static_cast<size_t>(image.cols) * channels * sizeof(T);
  auto* out = reinterpret_cast<unsigned char*>(a.mutable_data());
  for (int v = 0; v < image.rows; ++v) std::memcpy(out + v * row_bytes, image.ptr(v), row_bytes);
  return std::move(a);
}

// the array as C-contiguous, with its shape checked against the camera's image size
template <typename T>
py::array_t<T, py::array::c_style> Checked(const py::array& a, int width, int height, int channels,
                                           const char* what, const std::string& name) {
  const bool shape_ok = channels == 1 ? a.ndim() == 2 : a.ndim() == 3 && a.shape(2) == channels;
  if (!shape_ok) {
    throw InputError(
        "", 0, name,
        std::string("must be ") + what + " (" + std::to_string(a.ndim()) + " dimensions given)");
  }
  if (a.shape(0) != height || a.shape(1) != width) {
    throw InputError("", 0, name,
                     std::to_string(a.shape(1)) + " x " + std::to_string(a.shape(0)) +
                         " pixels; the camera's image is " + std::to_string(width) + " x " +
                         std::to_string(height));
  }
  return py::array_t<T, py::array::c_style>::ensure(a);
}

}  // namespace

py::array ImageToArray(const cv::Mat& image) {
  if (image.type() == CV_8UC3) return CopyOut<uint8_t>(image, 3);
  if (image.type() == CV_8UC1) return CopyOut<uint8_t>(image, 1);
  if (image.type() == CV_16UC1) return CopyOut<uint16_t>(image, 1);
  throw std::logic_error("ImageToArray: unexpected image type " + std::to_string(image.type()));
}

py::array DepthToMetres(const cv::Mat& depth, double depth_scale) {
  py::array_t<float> a({depth.rows, depth.cols});
  float* out = a.mutable_data();
  for (int v = 0; v < depth.rows; ++v) {
    const uint16_t* row = depth.ptr<uint16_t>(v);
    for (int u = 0; u < depth.cols; ++u) {
      *out++ = row[u] == 0 ? NAN : static_cast<float>(row[u] * depth_scale);
    }
  }
  return std::move(a);
}

cv::Mat RgbFromArray(const py::array& a, int width, int height, const std::string& name) {
  if (!py::isinstance<py::array_t<uint8_t>>(a))
    throw InputError("", 0, name, "must be a uint8 array (H x W x 3, RGB)");
  const auto c = Checked<uint8_t>(a, width, height, 3, "H x W x 3 (RGB)", name);
  return cv::Mat(height, width, CV_8UC3, const_cast<uint8_t*>(c.data())).clone();
}

cv::Mat MaskFromArray(const py::array& a, int width, int height, const std::string& name) {
  if (!py::isinstance<py::array_t<uint16_t>>(a))
    throw InputError("", 0, name, "must be a uint16 array (H x W instance ids, 0: no part)");
  const auto c = Checked<uint16_t>(a, width, height, 1, "H x W", name);
  return cv::Mat(height, width, CV_16UC1, const_cast<uint16_t*>(c.data())).clone();
}

cv::Mat DepthFromArray(const py::array& a, int width, int height, double depth_scale,
                       const std::string& name) {
  if (py::isinstance<py::array_t<uint16_t>>(a)) return MaskFromArray(a, width, height, name);
  if (!py::isinstance<py::array_t<float>>(a) && !py::isinstance<py::array_t<double>>(a)) {
    throw InputError("", 0, name,
                     "must be a uint16 array of depth units or a float array of metres (H x W)");
  }
  const auto c = Checked<double>(a, width, height, 1, "H x W", name);
  cv::Mat depth(height, width, CV_16UC1);
  const double* in = c.data();
  const double most = 65535 * depth_scale;
  for (int v = 0; v < height; ++v) {
    uint16_t* row = depth.ptr<uint16_t>(v);
    for (int u = 0; u < width; ++u, ++in) {
      const double z = *in;
      if (std::isnan(z) || z <= 0) {
        row[u] = 0;
        continue;
      }
      if (!(z <= most)) {
        throw InputError("", 0, name,
                         Format("%.4g m is beyond the 16-bit depth image's %.4g m", z, most) +
                             " at pixel (" + std::to_string(u) + ", " + std::to_string(v) +
                             "); allowed (0, 65535 x depth_scale] or NaN for no depth");
      }
      row[u] = static_cast<uint16_t>(std::lround(z / depth_scale));
    }
  }
  return depth;
}

}  // namespace traytwin::python
