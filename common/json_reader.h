#pragma once
/// Checked reads of the frame's JSON files (camera.json, tray.json, gt.json, poses.json): every
/// value is looked up by key, checked for its type and its allowed range, and every message
/// names the file and the dotted key (`holes[3].row`) with what is allowed.

#include <Eigen/Geometry>
#include <array>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace traytwin {

/// Reads a JSON file for the readers below: a regular file only (a FIFO is refused, never
/// waited on), valid JSON, no key twice in one object. Throws InputError naming the file.
nlohmann::json ReadJsonDocument(const std::string& path);

/// An allowed interval of a number, with the unit it is written in ("m", "px"; may be empty).
struct Bounds {
  double lo, hi;
  const char* unit = "";
  bool open_lo = false;  ///< lo itself is not allowed
  bool open_hi = false;
  bool Contains(double v) const;
  std::string Text() const;  ///< "(0, 1] m"
};

/// The values of one JSON object of `file`; `prefix` is the object's dotted key ("" for the
/// root). Each getter throws InputError naming the file and the dotted key when the key is
/// missing, of the wrong type, or out of its bounds.
class JsonReader {
 public:
  JsonReader(const nlohmann::json& object, std::string file, std::string prefix = "");

  const std::string& file() const { return file_; }
  /// Present and not null.
  bool Has(const char* key) const;
  /// `prefix.key` (`prefix` for an empty key).
  std::string Key(const std::string& key) const;
  [[noreturn]] void Fail(const std::string& key, const std::string& message) const;

  int Int(const char* key, int lo, int hi) const;
  double Number(const char* key, const Bounds& bounds) const;
  bool Flag(const char* key) const;
  std::string Text(const char* key) const;
  /// A 4x4 row-major rigid transform.
  Eigen::Isometry3d Pose(const char* key) const;
  /// Three finite numbers.
  Eigen::Vector3d Vector(const char* key) const;
  /// [row, col], two whole numbers.
  std::array<int, 2> Cell(const char* key) const;
  /// The items of the list `key`, each an object read as `key[i]`.
  std::vector<JsonReader> Items(const char* key) const;
  /// The object `key`.
  JsonReader Child(const char* key) const;
  /// The raw value of `key` (must be present).
  const nlohmann::json& At(const char* key) const;

 private:
  const nlohmann::json* object_;
  std::string file_;
  std::string prefix_;
};

/// "hole [2, 3]".
std::string HoleName(const std::array<int, 2>& hole);

/// The holes a file lists, each inside a `rows` x `cols` tray and listed once.
class HoleList {
 public:
  HoleList(int rows, int cols) : rows_(rows), cols_(cols) {}
  /// `item`'s `key`, [row, col]. Throws InputError naming the key when the hole is outside
  /// the tray or was listed before (naming where).
  std::array<int, 2> Read(const JsonReader& item, const char* key);
  /// A hole read otherwise (tray.json's `row` and `col`; `key` "" for the item itself),
  /// refused when listed before.
  void Add(const JsonReader& item, const char* key, const std::array<int, 2>& hole);

 private:
  int rows_, cols_;
  std::map<std::array<int, 2>, std::string> first_;  // where each hole was first listed
};

}  // namespace traytwin
