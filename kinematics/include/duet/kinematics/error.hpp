#pragma once
/// Errors for bad external data (URDF, mesh, setup, scene and query files): a value naming the file, the
/// element or field, and the offending value. Loaders return `Expected<T>`; they never throw for bad data and
/// never print.
#include <optional>
#include <string>
#include <utility>
#include <variant>

namespace duet {

/// What went wrong in an external file. `describe()` gives "file: field: message (value 'v')".
struct LoadError {
  std::string file;     ///< path of the file as given
  std::string field;    ///< element or JSON field path, e.g. "joint 'iiwa_joint_2'/origin" or "arms.left.urdf"
  std::string value;    ///< the offending value as text (may be empty)
  std::string message;  ///< what is wrong with it

  [[nodiscard]] std::string describe() const {
    std::string s = file;
    if (!field.empty()) s += ": " + field;
    s += ": " + message;
    if (!value.empty()) s += " (value '" + value + "')";
    return s;
  }
};

/// Either a T or a LoadError. Checked access: value() on an error aborts via std::bad_variant_access.
template <class T>
class [[nodiscard]] Expected {
 public:
  Expected(T value) : v_(std::move(value)) {}            // NOLINT(google-explicit-constructor)
  Expected(LoadError error) : v_(std::move(error)) {}    // NOLINT(google-explicit-constructor)
  [[nodiscard]] bool ok() const { return std::holds_alternative<T>(v_); }
  [[nodiscard]] const T& value() const& { return std::get<T>(v_); }
  [[nodiscard]] T& value() & { return std::get<T>(v_); }
  [[nodiscard]] T&& value() && { return std::get<T>(std::move(v_)); }
  [[nodiscard]] const LoadError& error() const { return std::get<LoadError>(v_); }

 private:
  std::variant<T, LoadError> v_;
};

}  // namespace duet
