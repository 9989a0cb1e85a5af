#pragma once
/// Checked reading of JSON data files (setup, scene, query): every accessor names the file and the field path
/// in its error. Used by the loaders of every module; not a hot path. Not thread-safe per instance.
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "duet/kinematics/error.hpp"
#include "duet/kinematics/geometry.hpp"
#include "duet/kinematics/types.hpp"

namespace duet {

/// Thrown inside a loader and converted to a LoadError at its boundary (never escapes a loader).
struct JsonFieldError {
  LoadError error;
};

class JsonReader {
 public:
  /// Parses `path`; returns a LoadError when the file is missing or not valid JSON.
  static Expected<nlohmann::json> parseFile(const std::string& path);

  explicit JsonReader(std::string file) : file_(std::move(file)) {}
  [[nodiscard]] const std::string& file() const { return file_; }

  /// Throws JsonFieldError naming `field`.
  [[noreturn]] void fail(const std::string& field, const std::string& value, const std::string& message) const;

  const nlohmann::json& require(const nlohmann::json& obj, const std::string& key, const std::string& path) const;
  [[nodiscard]] std::string string(const nlohmann::json& obj, const std::string& key, const std::string& path) const;
  [[nodiscard]] double number(const nlohmann::json& obj, const std::string& key, const std::string& path) const;
  /// A finite number > 0.
  [[nodiscard]] double positive(const nlohmann::json& obj, const std::string& key, const std::string& path) const;
  /// An array of exactly `n` finite numbers (n < 0: any length >= 1).
  [[nodiscard]] VectorX vector(const nlohmann::json& obj, const std::string& key, const std::string& path, int n) const;
  [[nodiscard]] Eigen::Vector3d vector3(const nlohmann::json& obj, const std::string& key, const std::string& path) const;
  /// {"xyz": [3], "rpy": [3]} (either may be omitted: zero).
  [[nodiscard]] Eigen::Isometry3d pose(const nlohmann::json& obj, const std::string& key, const std::string& path) const;
  /// The "xyz" and "rpy" members of `obj` itself (other members are ignored; both default to zero).
  [[nodiscard]] Eigen::Isometry3d inlinePose(const nlohmann::json& obj, const std::string& path) const;
  /// {"name"?, "type": box|sphere|cylinder|mesh, "size"|"radius"|"length"|"file"+"scale", "pose"?}; mesh files
  /// are resolved relative to `base_dir`.
  [[nodiscard]] PlacedShape shape(const nlohmann::json& obj, const std::string& path, const std::string& base_dir) const;
  /// Directory of the file (for relative paths).
  [[nodiscard]] std::string directory() const;
  /// `relative` resolved against directory() (absolute paths pass through).
  [[nodiscard]] std::string resolve(const std::string& relative) const;

 private:
  std::string file_;
};

}  // namespace duet
