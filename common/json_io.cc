#include "common/json_io.h"

#include <cmath>
#include <fstream>

#include "common/errors.h"
#include "common/input_checks.h"
#include "common/output_file.h"

namespace traytwin {

nlohmann::json PoseToJson(const Eigen::Isometry3d& X) {
  nlohmann::json rows = nlohmann::json::array();
  const Eigen::Matrix4d M = X.matrix();
  for (int r = 0; r < 4; ++r) {
    rows.push_back({M(r, 0), M(r, 1), M(r, 2), M(r, 3)});
  }
  return rows;
}

nlohmann::json VectorToJson(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

nlohmann::json ReadJsonFile(const std::string& path) {
  // a directory or FIFO is refused before anything is opened (a FIFO would block)
  const std::string text = ReadRegularFile(path);
  try {
    return nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    // parse errors, and numbers too large for a double (out_of_range)
    throw InputError(path, 0, "", std::string("not valid JSON: ") + e.what());
  }
}

void WriteJsonFile(const std::string& path, const nlohmann::json& j) {
  WriteOutputFile(path, j.dump(2) + "\n");
}

namespace {

const nlohmann::json& Require(const nlohmann::json& j, const std::string& key,
                              const std::string& file) {
  if (!j.is_object() || !j.contains(key)) throw InputError(file, 0, key, "missing");
  return j.at(key);
}

}  // namespace

double GetNumber(const nlohmann::json& j, const std::string& key, const std::string& file) {
  const auto& v = Require(j, key, file);
  if (!v.is_number()) throw InputError(file, 0, key, "expected a number, got " + v.dump());
  const double x = v.get<double>();
  if (!std::isfinite(x)) throw InputError(file, 0, key, "expected a finite number");
  return x;
}

int GetInt(const nlohmann::json& j, const std::string& key, const std::string& file) {
  const auto& v = Require(j, key, file);
  if (!v.is_number_integer())
    throw InputError(file, 0, key, "expected a whole number, got " + v.dump());
  return v.get<int>();
}

Eigen::Isometry3d GetPose(const nlohmann::json& j, const std::string& key,
                          const std::string& file) {
  const auto& v = Require(j, key, file);
  Eigen::Matrix4d M;
  bool ok = v.is_array() && v.size() == 4;
  for (int r = 0; ok && r < 4; ++r) {
    ok = v[r].is_array() && v[r].size() == 4;
    for (int c = 0; ok && c < 4; ++c) {
      ok = v[r][c].is_number();
      if (ok) M(r, c) = v[r][c].get<double>();
    }
  }
  if (!ok || !M.allFinite())
    throw InputError(file, 0, key, "expected a 4x4 array of numbers (row-major)");
  const Eigen::Matrix3d R = M.topLeftCorner<3, 3>();
  if ((R * R.transpose() - Eigen::Matrix3d::Identity()).norm() > 1e-6 || R.determinant() < 0 ||
      M.row(3) != Eigen::RowVector4d(0, 0, 0, 1)) {
    throw InputError(
        file, 0, key,
        "is not a rigid transform (rotation not orthonormal, or last row not 0 0 0 1)");
  }
  Eigen::Isometry3d X;
  X.matrix() = M;
  return X;
}

Eigen::Vector3d GetVector(const nlohmann::json& j, const std::string& key,
                          const std::string& file) {
  const auto& v = Require(j, key, file);
  Eigen::Vector3d out;
  bool ok = v.is_array() && v.size() == 3;
  for (int i = 0; ok && i < 3; ++i) {
    ok = v[i].is_number();
    if (ok) out[i] = v[i].get<double>();
  }
  if (!ok || !out.allFinite()) throw InputError(file, 0, key, "expected an array of 3 numbers");
  return out;
}

}  // namespace traytwin
