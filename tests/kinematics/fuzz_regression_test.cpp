// Inputs found by fuzzing the URDF loader (fuzz/urdf_fuzz.cpp, docs/reliability.md), replayed through the
// normal build. Files under tests/data/fuzz/urdf/ use the fuzz target's format: a "<base_link> <tip_link>" line,
// then the URDF text. Leaks show under the sanitizer build (tools/sanitize.sh), which runs these tests too.
#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

#include "duet/kinematics/robot_model.hpp"
#include "test_paths.hpp"

using namespace duet;

namespace {

// "<prefix><i>" built by appending: GCC 12's -Wrestrict misfires on `linkName('l', i)` at -O2.
std::string linkName(char prefix, int i) {
  std::string out(1, prefix);
  out.append(std::to_string(i));
  return out;
}

struct FuzzInput {
  std::string base_link, tip_link, xml;
};

FuzzInput readFuzzInput(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::string header;
  std::getline(in, header);
  FuzzInput f;
  std::istringstream(header) >> f.base_link >> f.tip_link;
  std::stringstream rest;
  rest << in.rdbuf();
  f.xml = rest.str();
  return f;
}

// A serial chain base -> l1 -> ... -> l<n> of revolute joints j1..jn (joint k: parent l<k-1>, child l<k>), with
// the parent of joint `k` replaced by link `parent_of_k` when >= 0.
std::string chainUrdf(int n, int k, int parent_of_k) {
  std::ostringstream s;
  s << "<?xml version=\"1.0\"?>\n<robot name=\"chain\">\n  <link name=\"l0\"/>\n";
  for (int i = 1; i <= n; ++i) s << "  <link name=\"l" << i << "\"/>\n";
  for (int i = 1; i <= n; ++i) {
    const int parent = (i == k && parent_of_k >= 0) ? parent_of_k : i - 1;
    s << "  <joint name=\"j" << i << "\" type=\"revolute\"><parent link=\"l" << parent << "\"/><child link=\"l" << i
      << "\"/><origin xyz=\"0 0 0.1\" rpy=\"0 0 0\"/><axis xyz=\"0 0 1\"/>"
      << "<limit lower=\"-1\" upper=\"1\" velocity=\"1\" effort=\"1\"/></joint>\n";
  }
  s << "</robot>\n";
  return s.str();
}

}  // namespace

TEST_CASE("every committed URDF fuzz input loads or gives an error that names the file and says what is wrong",
          "[kinematics][fuzz]") {
  const std::filesystem::path dir = test::sourcePath("tests/data/fuzz/urdf");
  int replayed = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    if (!entry.is_regular_file() || entry.path().extension() != ".txt") continue;
    const FuzzInput f = readFuzzInput(entry.path());
    INFO(entry.path().filename().string());
    auto m = RobotModel::fromUrdfString(f.xml, f.base_link, f.tip_link, "fuzz.urdf", dir.string());
    if (!m.ok()) {
      CHECK(m.error().file == "fuzz.urdf");
      CHECK_FALSE(m.error().message.empty());
    }
    ++replayed;
  }
  CHECK(replayed >= 1);
}

TEST_CASE("the fuzzed joint self-loop is rejected as a joint cycle", "[kinematics][fuzz]") {
  const FuzzInput f = readFuzzInput(test::sourcePath("tests/data/fuzz/urdf/joint_self_loop_leak.txt"));
  auto m = RobotModel::fromUrdfString(f.xml, f.base_link, f.tip_link, "fuzz.urdf", ".");
  REQUIRE_FALSE(m.ok());
  CHECK(m.error().field == "link 'iiwa_link_6'");
  CHECK(m.error().message.find("cycle") != std::string::npos);
}

TEST_CASE("a joint cycle is rejected when the chain runs into it and ignored when it lies off the chain",
          "[kinematics][fuzz]") {
  std::mt19937 rng(20240917);
  for (int trial = 0; trial < 200; ++trial) {
    const int n = std::uniform_int_distribution<int>(2, 9)(rng);
    const int k = std::uniform_int_distribution<int>(1, n)(rng);           // joint whose parent is redirected
    const int loop_end = std::uniform_int_distribution<int>(k, n)(rng);    // l<k> .. l<loop_end> form a cycle
    const int tip = std::uniform_int_distribution<int>(0, n)(rng);
    INFO("trial " << trial << ": n " << n << ", joint " << k << " parent l" << loop_end << ", tip l" << tip);
    auto m = RobotModel::fromUrdfString(chainUrdf(n, k, loop_end), "l0", linkName('l', tip), "cycle.urdf", ".");
    if (tip >= k) {
      // Walking up from the tip enters the cycle and never reaches the base.
      REQUIRE_FALSE(m.ok());
      CHECK(m.error().message.find("cycle") != std::string::npos);
    } else {
      REQUIRE(m.ok());
      CHECK(m.value().dof() == tip);
    }
  }
}

TEST_CASE("fixed joints that form a cycle or give a link two parents are rejected instead of recursing forever",
          "[kinematics][fuzz]") {
  {
    const FuzzInput f = readFuzzInput(test::sourcePath("tests/data/fuzz/urdf/fixed_joint_cycle_stack_overflow.txt"));
    auto m = RobotModel::fromUrdfString(f.xml, f.base_link, f.tip_link, "fuzz.urdf", ".");
    REQUIRE_FALSE(m.ok());
    CHECK(m.error().message.find("reached twice") != std::string::npos);
  }
  std::mt19937 rng(917);
  for (int trial = 0; trial < 100; ++trial) {
    // A chain l0..l<n>, with fixed links f1..f<m> hanging off chain link l<c>: f1 <- l<c>, f<i+1> <- f<i>, and a
    // closing joint from f<m> back to f<back> (a cycle) or from another chain link to f<back> (two parents).
    const int n = std::uniform_int_distribution<int>(1, 6)(rng);
    const int c = std::uniform_int_distribution<int>(0, n)(rng);
    const int m = std::uniform_int_distribution<int>(1, 4)(rng);
    const int back = std::uniform_int_distribution<int>(1, m)(rng);
    const bool cycle = std::uniform_int_distribution<int>(0, 1)(rng) == 1;
    const int other = (c + 1) % (n + 1);
    std::string xml = chainUrdf(n, -1, -1);
    std::ostringstream extra;
    for (int i = 1; i <= m; ++i) extra << "  <link name=\"f" << i << "\"/>\n";
    for (int i = 1; i <= m; ++i)
      extra << "  <joint name=\"fj" << i << "\" type=\"fixed\"><parent link=\"" << (i == 1 ? linkName('l', c) : linkName('f', i - 1))
            << "\"/><child link=\"f" << i << "\"/></joint>\n";
    const std::string closing_parent = cycle ? linkName('f', m) : linkName('l', other);
    extra << "  <joint name=\"close\" type=\"fixed\"><parent link=\"" << closing_parent << "\"/><child link=\"f" << back
          << "\"/></joint>\n";
    xml.insert(xml.rfind("</robot>"), extra.str());
    INFO("trial " << trial << ": n " << n << ", off l" << c << ", " << m << " fixed links, back to f" << back
                  << (cycle ? " (cycle)" : " (second parent " + linkName('l', other) + ")"));
    auto model = RobotModel::fromUrdfString(xml, "l0", linkName('l', n), "cycle.urdf", ".");
    REQUIRE_FALSE(model.ok());
    CHECK(model.error().message.find("reached twice") != std::string::npos);
  }
}
