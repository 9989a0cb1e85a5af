#include "duet/kinematics/json_reader.hpp"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "duet/kinematics/lie.hpp"
#include "duet/kinematics/names.hpp"

namespace duet {

namespace {

// SAX pass that records the field path ("options.time_limit", "start.left[2]") of the value the parser fails on.
class FieldTracker : public nlohmann::json_sax<nlohmann::json> {
 public:
  std::string error_field;

  bool null() override { return value(); }
  bool boolean(bool) override { return value(); }
  bool number_integer(number_integer_t) override { return value(); }
  bool number_unsigned(number_unsigned_t) override { return value(); }
  bool number_float(number_float_t, const string_t&) override { return value(); }
  bool string(string_t&) override { return value(); }
  bool binary(binary_t&) override { return value(); }
  bool start_object(std::size_t) override {
    value();
    stack_.push_back({false, "", -1});
    return true;
  }
  bool key(string_t& k) override {
    stack_.back().key = k;
    return true;
  }
  bool end_object() override {
    stack_.pop_back();
    return true;
  }
  bool start_array(std::size_t) override {
    value();
    stack_.push_back({true, "", -1});
    return true;
  }
  bool end_array() override {
    stack_.pop_back();
    return true;
  }
  bool parse_error(std::size_t, const std::string&, const nlohmann::json::exception&) override {
    value();  // the failing value takes the next array slot
    error_field.clear();
    for (const Frame& fr : stack_) {
      if (fr.array) {
        error_field.push_back('[');
        error_field.append(std::to_string(fr.index));
        error_field.push_back(']');
      } else {
        if (!error_field.empty()) error_field.push_back('.');
        error_field.append(fr.key);
      }
    }
    return false;
  }

 private:
  struct Frame {
    bool array;
    std::string key;
    long index;
  };
  bool value() {
    if (!stack_.empty() && stack_.back().array) ++stack_.back().index;
    return true;
  }
  std::vector<Frame> stack_;
};

}  // namespace

Expected<nlohmann::json> JsonReader::parseFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return LoadError{path, "", "", "cannot open file"};
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string text = ss.str();
  try {
    return nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    return LoadError{path, "", "", std::string("invalid JSON: ") + e.what()};
  } catch (const nlohmann::json::exception& e) {
    // A number beyond the range of double (e.g. 1e999, how an infinity gets into a file): the parser names
    // the token but not the field; a second, path-tracking pass finds it.
    const std::string what = e.what();
    const auto a = what.find('\''), b = what.rfind('\'');
    const std::string token = a != std::string::npos && b > a ? what.substr(a + 1, b - a - 1) : "";
    FieldTracker tracker;
    (void)nlohmann::json::sax_parse(text, &tracker);
    return LoadError{path, tracker.error_field, token,
                     "invalid JSON: a number outside the range of double (JSON has no infinity)"};
  }
}

void JsonReader::fail(const std::string& field, const std::string& value, const std::string& message) const {
  throw JsonFieldError{LoadError{file_, field, value, message}};
}

static std::string join(const std::string& path, const std::string& key) { return path.empty() ? key : path + "." + key; }

static std::string dumpShort(const nlohmann::json& j) {
  std::string s = j.dump();
  if (s.size() > 80) s = s.substr(0, 77) + "...";
  return s;
}

const nlohmann::json& JsonReader::require(const nlohmann::json& obj, const std::string& key, const std::string& path) const {
  if (!obj.is_object()) fail(path.empty() ? "(root)" : path, dumpShort(obj), "expected an object");
  auto it = obj.find(key);
  if (it == obj.end()) fail(join(path, key), "", "missing field");
  return *it;
}

std::string JsonReader::string(const nlohmann::json& obj, const std::string& key, const std::string& path) const {
  const auto& v = require(obj, key, path);
  if (!v.is_string()) fail(join(path, key), dumpShort(v), "expected a string");
  return v.get<std::string>();
}

double JsonReader::number(const nlohmann::json& obj, const std::string& key, const std::string& path) const {
  const auto& v = require(obj, key, path);
  if (!v.is_number()) fail(join(path, key), dumpShort(v), "expected a number");
  const double d = v.get<double>();
  if (!std::isfinite(d)) fail(join(path, key), dumpShort(v), "expected a finite number");
  return d;
}

double JsonReader::positive(const nlohmann::json& obj, const std::string& key, const std::string& path) const {
  const double d = number(obj, key, path);
  if (!(d > 0.0)) fail(join(path, key), dumpShort(obj.at(key)), "must be > 0");
  return d;
}

VectorX JsonReader::vector(const nlohmann::json& obj, const std::string& key, const std::string& path, int n) const {
  const auto& v = require(obj, key, path);
  const std::string field = join(path, key);
  if (!v.is_array()) fail(field, dumpShort(v), "expected an array of numbers");
  if (n >= 0 && static_cast<int>(v.size()) != n)
    fail(field, dumpShort(v), "expected " + std::to_string(n) + " numbers, got " + std::to_string(v.size()));
  if (v.empty()) fail(field, dumpShort(v), "expected a non-empty array");
  if (static_cast<int>(v.size()) > kMaxDof) fail(field, dumpShort(v), "more than " + std::to_string(kMaxDof) + " numbers");
  VectorX out(static_cast<Eigen::Index>(v.size()));
  for (std::size_t i = 0; i < v.size(); ++i) {
    // JSON has no NaN; nlohmann writes NaN as null, so a null here is usually a NaN that was serialized.
    if (!v[i].is_number()) fail(field + "[" + std::to_string(i) + "]", dumpShort(v[i]), "expected a finite number");
    out[static_cast<Eigen::Index>(i)] = v[i].get<double>();
    if (!std::isfinite(out[static_cast<Eigen::Index>(i)])) fail(field + "[" + std::to_string(i) + "]", dumpShort(v[i]), "expected a finite number");
  }
  return out;
}

Eigen::Vector3d JsonReader::vector3(const nlohmann::json& obj, const std::string& key, const std::string& path) const {
  return vector(obj, key, path, 3).head<3>();
}

Eigen::Isometry3d JsonReader::pose(const nlohmann::json& obj, const std::string& key, const std::string& path) const {
  const auto& p = require(obj, key, path);
  const std::string field = join(path, key);
  if (!p.is_object()) fail(field, dumpShort(p), "expected an object {\"xyz\": [3], \"rpy\": [3]}");
  for (auto it = p.begin(); it != p.end(); ++it)
    if (it.key() != "xyz" && it.key() != "rpy")
      fail(join(field, it.key()), dumpShort(it.value()), "unknown pose field (expected xyz, rpy)" + didYouMean(it.key(), {"xyz", "rpy"}));
  return inlinePose(p, field);
}

Eigen::Isometry3d JsonReader::inlinePose(const nlohmann::json& p, const std::string& field) const {
  const Eigen::Vector3d xyz = p.contains("xyz") ? vector3(p, "xyz", field) : Eigen::Vector3d::Zero();
  const Eigen::Vector3d rpy = p.contains("rpy") ? vector3(p, "rpy", field) : Eigen::Vector3d::Zero();
  return poseFromXyzRpy(xyz, rpy);
}

PlacedShape JsonReader::shape(const nlohmann::json& obj, const std::string& path, const std::string& base_dir) const {
  if (!obj.is_object()) fail(path, dumpShort(obj), "expected a shape object");
  PlacedShape ps;
  if (obj.contains("name")) ps.name = string(obj, "name", path);
  const std::string type = string(obj, "type", path);
  if (type == "box") {
    ps.shape.type = Shape::Type::kBox;
    ps.shape.box_size = vector3(obj, "size", path);
    if (!(ps.shape.box_size.minCoeff() > 0.0)) fail(join(path, "size"), dumpShort(obj.at("size")), "box sizes must be > 0");
  } else if (type == "sphere") {
    ps.shape.type = Shape::Type::kSphere;
    ps.shape.radius = positive(obj, "radius", path);
  } else if (type == "cylinder") {
    ps.shape.type = Shape::Type::kCylinder;
    ps.shape.radius = positive(obj, "radius", path);
    ps.shape.length = positive(obj, "length", path);
  } else if (type == "mesh") {
    ps.shape.type = Shape::Type::kMesh;
    std::filesystem::path f(string(obj, "file", path));
    if (f.is_relative()) f = std::filesystem::path(base_dir) / f;
    ps.shape.mesh_file = f.lexically_normal().string();
    if (obj.contains("scale")) {
      ps.shape.mesh_scale = vector3(obj, "scale", path);
      if (!(ps.shape.mesh_scale.minCoeff() > 0.0)) fail(join(path, "scale"), dumpShort(obj.at("scale")), "scale must be > 0");
    }
  } else {
    fail(join(path, "type"), type, "unknown shape type (expected box, sphere, cylinder or mesh)");
  }
  if (obj.contains("pose")) ps.X_PS = pose(obj, "pose", path);
  return ps;
}

std::string JsonReader::directory() const {
  const auto dir = std::filesystem::path(file_).parent_path();
  return dir.empty() ? std::string(".") : dir.string();
}

std::string JsonReader::resolve(const std::string& relative) const {
  std::filesystem::path p(relative);
  if (p.is_relative()) p = std::filesystem::path(directory()) / p;
  return p.lexically_normal().string();
}

}  // namespace duet
