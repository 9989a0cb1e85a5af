#pragma once
// Shared helpers of the libFuzzer targets (docs/reliability.md): a per-process scratch directory laid out like
// robots/ (urdf/ and meshes/ link to the shipped data, so relative paths in fuzzed files resolve), and writing
// one input there. Not part of the library; single-threaded like libFuzzer's driver.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>
#include <unistd.h>

namespace duet::fuzz {

/// The shipped robot data (set by fuzz/CMakeLists.txt).
inline const std::filesystem::path& robotsDir() {
  static const std::filesystem::path dir(DUET_ROBOTS_DIR);
  return dir;
}

/// A fresh directory <tmp>/duet_fuzz_<pid>/ with urdf/ and meshes/ linked to robots/ and empty setups/,
/// scenes/, queries/ subdirectories; removed at exit.
inline const std::filesystem::path& scratchDir() {
  static const std::filesystem::path dir = [] {
    namespace fs = std::filesystem;
    const fs::path d = fs::temp_directory_path() / ("duet_fuzz_" + std::to_string(::getpid()));
    fs::remove_all(d);
    for (const char* sub : {"setups", "scenes", "queries"}) fs::create_directories(d / sub);
    for (const char* sub : {"urdf", "meshes"}) fs::create_directory_symlink(robotsDir() / sub, d / sub);
    std::atexit([] { std::error_code ec; fs::remove_all(scratchDir(), ec); });
    return d;
  }();
  return dir;
}

/// Writes the fuzz input to scratchDir()/relative and returns the path.
inline std::string writeInput(const std::string& relative, const std::uint8_t* data, std::size_t size) {
  const std::filesystem::path path = scratchDir() / relative;
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  return path.string();
}

/// A finding the sanitizers would not see (an accepted file that breaks a loader's promise): abort, so
/// libFuzzer saves the input.
inline void require(bool condition) {
  if (!condition) std::abort();
}

}  // namespace duet::fuzz
