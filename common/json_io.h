#pragma once
/// JSON helpers shared by the file formats: poses as 4x4 row-major arrays, vectors as arrays,
/// file writes (common/output_file.h), and reads that name the file and key on error.

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>
#include <string>

namespace traytwin {

nlohmann::json PoseToJson(const Eigen::Isometry3d& X);
nlohmann::json VectorToJson(const Eigen::Vector3d& v);

/// Parses `path`; throws InputError naming the file on a missing file or a syntax error.
nlohmann::json ReadJsonFile(const std::string& path);
/// Writes with 2-space indentation as WriteOutputFile does (common/output_file.h): a regular
/// file replaced whole and synced, a symbolic link's target, a character device written
/// through; throws InputError for a path no output goes to, IoError when writing fails.
void WriteJsonFile(const std::string& path, const nlohmann::json& j);

/// `j[key]` as the given type; throws InputError naming `file` and `key` when absent or wrong.
double GetNumber(const nlohmann::json& j, const std::string& key, const std::string& file);
int GetInt(const nlohmann::json& j, const std::string& key, const std::string& file);
Eigen::Isometry3d GetPose(const nlohmann::json& j, const std::string& key, const std::string& file);
Eigen::Vector3d GetVector(const nlohmann::json& j, const std::string& key, const std::string& file);

}  // namespace traytwin
