#pragma once
#include <string>

namespace duet::test {
/// Absolute path of a file under the project's robots/ directory (e.g. "setups/dual_ur5.json").
std::string robotsPath(const std::string& relative);
/// Absolute path under the source tree / the build tree.
std::string sourcePath(const std::string& relative);
std::string binaryPath(const std::string& relative);
}  // namespace duet::test
