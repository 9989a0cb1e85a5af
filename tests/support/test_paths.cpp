#include "test_paths.hpp"

std::string duet::test::robotsPath(const std::string& relative) { return std::string(DUET_ROBOTS_DIR) + "/" + relative; }
std::string duet::test::sourcePath(const std::string& relative) { return std::string(DUET_SOURCE_DIR) + "/" + relative; }
std::string duet::test::binaryPath(const std::string& relative) { return std::string(DUET_BINARY_DIR) + "/" + relative; }
