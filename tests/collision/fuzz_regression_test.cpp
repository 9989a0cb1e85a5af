// Mesh-loader findings from the fuzzing work (fuzz/mesh_fuzz.cpp, docs/reliability.md), replayed through the
// normal build.
#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>

#include "duet/collision/mesh.hpp"
#include "test_paths.hpp"

using namespace duet;

TEST_CASE("a mesh vertex that overflows when scaled is rejected naming its line, never returned as infinite",
          "[collision][fuzz]") {
  const auto dir = std::filesystem::temp_directory_path() / "duet_fuzz_regression";
  std::filesystem::create_directories(dir);
  const std::string path = (dir / "scaled.obj").string();
  std::mt19937 rng(31);
  // Magnitudes in [1.5, 2] with random signs: a scale of max/1.2 overflows every coordinate, 1e300 none.
  std::uniform_real_distribution<double> magnitude(1.5, 2.0);
  std::bernoulli_distribution negative(0.5);
  auto coord = [&](std::mt19937& g) { return negative(g) ? -magnitude(g) : magnitude(g); };
  for (int trial = 0; trial < 50; ++trial) {
    const int n = std::uniform_int_distribution<int>(4, 12)(rng);
    std::ofstream out(path, std::ios::trunc);
    for (int i = 0; i < n; ++i) {
      const Eigen::Vector3d p(coord(rng), coord(rng), coord(rng));
      out << "v " << p.x() << " " << p.y() << " " << p.z() << "\n";
    }
    out << "f 1 2 3\n";
    out.close();
    const bool expect_overflow = trial % 2 == 0;
    const double s = expect_overflow ? std::numeric_limits<double>::max() / 1.2 : 1e300;
    INFO("trial " << trial << ", scale " << s);
    auto mesh = loadMesh(path, Eigen::Vector3d::Constant(s));
    if (expect_overflow) {
      REQUIRE_FALSE(mesh.ok());
      CHECK(mesh.error().field.rfind("line ", 0) == 0);
      CHECK(mesh.error().message.find("overflow") != std::string::npos);
    } else {
      REQUIRE(mesh.ok());
      for (const auto& v : mesh.value().vertices) CHECK(v.allFinite());
    }
  }
}
