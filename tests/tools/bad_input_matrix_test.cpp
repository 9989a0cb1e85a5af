// The bad-input matrix of docs/errors.md: every row is one of these tests. Most drive the real `duet plan`
// program on generated bad files in a scratch directory and check the exit code and that stderr names the
// file, the field and the value; the rest check the library's statuses for inputs a file cannot express (NaN,
// planner settings). Test names are cited by the rows of docs/errors.md.
#include <sys/wait.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>

#include "duet/engine/pipeline.hpp"
#include "duet/engine/problem.hpp"
#include "test_paths.hpp"

using namespace duet;
using nlohmann::json;
namespace fs = std::filesystem;

namespace {

const double kNaN = std::numeric_limits<double>::quiet_NaN();
const double kInf = std::numeric_limits<double>::infinity();

fs::path scratch() {
  static const fs::path dir = [] {
    const fs::path d = fs::temp_directory_path() / ("duet_bad_input_matrix_" + std::to_string(::getpid()));
    fs::remove_all(d);
    fs::create_directories(d);
    return d;
  }();
  return dir;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

json readJson(const std::string& path) {
  std::ifstream in(path);
  return json::parse(in);
}

std::string writeText(const std::string& name, const std::string& text) {
  const fs::path p = scratch() / name;
  std::ofstream(p, std::ios::binary) << text;
  return p.string();
}

std::string writeJson(const std::string& name, const json& j) { return writeText(name, j.dump(1)); }

std::string replaceOnce(std::string s, const std::string& from, const std::string& to) {
  const std::size_t p = s.find(from);
  REQUIRE(p != std::string::npos);
  return s.replace(p, from.size(), to);
}

std::string shellQuote(const std::string& s) {
  std::string out(1, '\'');
  for (char c : s) {
    if (c == '\'') out.append("'\\''");
    else out.push_back(c);
  }
  out.push_back('\'');
  return out;
}

struct CliRun {
  int code = -1;  ///< exit code; -1 when the program died from a signal
  std::string out, err;
};

/// Runs the duet program with `args`, capturing stdout and stderr.
CliRun runDuet(const std::vector<std::string>& args) {
  static int counter = 0;
  const std::string binary = test::binaryPath("bin/duet");
  INFO("the duet program is built by the duet_cli target: " << binary);
  REQUIRE(fs::exists(binary));
  const std::string tag = std::to_string(++counter);
  const fs::path out = scratch() / ("stdout_" + tag), err = scratch() / ("stderr_" + tag);
  std::string cmd = shellQuote(binary);
  for (const auto& a : args) {
    cmd.push_back(' ');
    cmd.append(shellQuote(a));
  }
  cmd.append(" >");
  cmd.append(shellQuote(out.string()));
  cmd.append(" 2>");
  cmd.append(shellQuote(err.string()));
  const int status = std::system(cmd.c_str());
  CliRun r;
  r.code = status != -1 && WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = slurp(out);
  r.err = slurp(err);
  return r;
}

CliRun plan(const std::string& query_file) {
  return runDuet({"plan", query_file, "--out", (scratch() / "out").string()});
}

/// Exit code 2 and every needle (file, field, value, ...) in stderr.
void expectBadInput(const CliRun& r, const std::vector<std::string>& needles) {
  INFO("stdout: " << r.out << "\nstderr: " << r.err);
  CHECK(r.code == 2);
  for (const auto& n : needles) CHECK_THAT(r.err, Catch::Contains(n));
}

/// The first recorded query of a platforms cell (valid start and goal by construction).
json platformQuery(const std::string& setup, const std::string& scene, const std::string& constraint) {
  const json sets = readJson(test::robotsPath("queries/platforms.json"));
  for (const auto& c : sets.at("cells"))
    if (c.at("setup").get<std::string>().find(setup) != std::string::npos &&
        c.at("scene").get<std::string>().find(scene) != std::string::npos && c.at("constraint") == constraint)
      return c.at("queries").at(0);
  FAIL("no platforms cell " << setup << "/" << scene << "/" << constraint);
  return {};
}

/// A valid query: two UR5, sparse scene, T1, configurations of the first recorded query, absolute paths.
json ur5Query() {
  const json rec = platformQuery("dual_ur5", "ur5_sparse", "T1");
  return {{"setup", test::robotsPath("setups/dual_ur5.json")},
          {"scene", test::robotsPath("scenes/ur5_sparse.json")},
          {"constraint", "T1"},
          {"start", {{"left", rec.at("start").at("left")}, {"right", rec.at("start").at("right")}}},
          {"goal", {{"left", rec.at("goal").at("left")}, {"right", rec.at("goal").at("right")}}},
          {"options", {{"seed", 1}, {"time_limit", 5}}}};
}

/// The dual UR5 setup with absolute URDF paths (so a modified copy can live in the scratch directory).
json ur5Setup() {
  json s = readJson(test::robotsPath("setups/dual_ur5.json"));
  for (const char* a : {"left", "right"}) s["arms"][a]["urdf"] = test::robotsPath("urdf/ur5.urdf");
  return s;
}

/// A query of ur5Query() planned on a modified setup.
std::string queryWithSetup(const std::string& name, const json& setup) {
  json q = ur5Query();
  q["setup"] = writeJson(name + "_setup.json", setup);
  return writeJson(name + "_query.json", q);
}

const Problem& ur5Problem() {
  static const Problem p = [] {
    ProblemSpec spec;
    spec.setup_file = test::robotsPath("setups/dual_ur5.json");
    spec.scene_file = test::robotsPath("scenes/ur5_sparse.json");
    auto loaded = loadProblem(spec);
    if (!loaded.ok()) throw std::runtime_error(loaded.error().describe());
    return std::move(loaded).value();
  }();
  return p;
}

VectorX toVector(const json& a) {
  VectorX v(static_cast<Eigen::Index>(a.size()));
  for (std::size_t i = 0; i < a.size(); ++i) v[static_cast<Eigen::Index>(i)] = a[i].get<double>();
  return v;
}

/// World position of the centre of the T1 held object (a box in the left tool frame) at a configuration
/// endpoint of ur5Query().
Eigen::Vector3d heldObjectCentre(const json& endpoint) {
  const Eigen::Isometry3d X_WT = ur5Problem().setup->arm(Arm::kLeft).toolPose(toVector(endpoint.at("left")));
  return X_WT * Eigen::Vector3d(0.0, 0.2, 0.11);
}

/// The status of a configuration endpoint of ur5Query() on the dual UR5 with `scene_file` (T1).
StateStatus statusIn(const std::string& scene_file, const json& endpoint) {
  ProblemSpec spec;
  spec.setup_file = test::robotsPath("setups/dual_ur5.json");
  spec.scene_file = scene_file;
  spec.system.reachability_samples = 0;
  auto p = loadProblem(spec);
  REQUIRE(p.ok());
  const BimanualSystem& sys = *p.value().system;
  SystemWorkspace ws(sys.world());
  return sys.checkExternal(sys.fromLeftRight(toVector(endpoint.at("left")), toVector(endpoint.at("right"))), ws);
}

/// The sparse UR5 scene plus a sphere obstacle named "blocker".
std::string sceneWithBlocker(const std::string& name, const Eigen::Vector3d& p, double radius) {
  json sc = readJson(test::robotsPath("scenes/ur5_sparse.json"));
  sc["obstacles"].push_back({{"name", "blocker"}, {"type", "sphere"}, {"radius", radius},
                             {"pose", {{"xyz", {p.x(), p.y(), p.z()}}}}});
  return writeJson(name, sc);
}

}  // namespace

// ---------------------------------------------------------------------------------------------------------------
// Query files
// ---------------------------------------------------------------------------------------------------------------

TEST_CASE("duet plan exits 2 naming the query file when it is missing, not JSON, NaN-bearing or not an object",
          "[tools][bad_input]") {
  const std::string missing = (scratch() / "no_such_query.json").string();
  expectBadInput(plan(missing), {missing, "cannot open file"});
  const std::string syntax = test::sourcePath("tests/data/bad/query_syntax_error.json");
  expectBadInput(plan(syntax), {syntax, "invalid JSON", "line 3"});
  // JSON has no NaN or Infinity literals: a file carrying them is not JSON.
  std::string text = ur5Query().dump(1);
  const std::string nan_file = writeText("nan_literal.json", replaceOnce(text, "\"time_limit\": 5", "\"time_limit\": NaN"));
  expectBadInput(plan(nan_file), {nan_file, "invalid JSON"});
  const std::string inf_file = writeText("inf_literal.json", replaceOnce(text, "\"time_limit\": 5", "\"time_limit\": Infinity"));
  expectBadInput(plan(inf_file), {inf_file, "invalid JSON"});
  const std::string array = writeText("array.json", "[1, 2, 3]");
  expectBadInput(plan(array), {array, "a query must be a JSON object"});
}

TEST_CASE("duet plan exits 2 naming the file, the field and the value for each missing, unknown or mistyped query field",
          "[tools][bad_input]") {
  struct Case {
    const char* pointer;  // JSON pointer to set (value null with erase = true: remove)
    json value;
    bool erase;
    std::vector<std::string> needles;  // besides the file
  };
  const std::vector<Case> cases = {
      {"/setup", nullptr, true, {"setup", "missing field"}},
      {"/start", nullptr, true, {"start", "missing field"}},
      {"/goal", nullptr, true, {"goal", "missing field"}},
      {"/setup", 3, false, {"setup", "expected a string", "'3'"}},
      {"/scene", json::array(), false, {"scene", "expected a string", "'[]'"}},
      {"/frobnicate", 1, false, {"frobnicate", "unknown field"}},
      {"/start", 5, false, {"start", "must be an object", "'5'"}},
      {"/start", json::object(), false, {"start", "needs \"left\" and \"right\""}},
      {"/start/left", "x", false, {"start.left", "expected an array of numbers", "'\"x\"'"}},
      {"/start/left/2", nullptr, false, {"start.left[2]", "expected a finite number", "'null'"}},
      {"/goal/right/0", "a", false, {"goal.right[0]", "expected a finite number", "'\"a\"'"}},
      {"/goal/right", json::array(), false, {"goal.right", "non-empty array"}},
      {"/goal", {{"pose", {{"xyz", {0.5, 0.1}}}}}, false, {"goal.pose.xyz", "expected 3 numbers, got 2", "[0.5,0.1]"}},
      {"/goal", {{"pose", {{"xyz", {0.5, 0.1, 0.4}}, {"quat", {0, 0, 0, 1}}}}}, false, {"goal.pose.quat", "unknown pose field"}},
      {"/goal", {{"pose", {{"xyz", {0.5, nullptr, 0.4}}}}}, false, {"goal.pose.xyz[1]", "expected a finite number", "'null'"}},
      {"/constraint", 7, false, {"constraint", "must be a transform name", "'7'"}},
      {"/constraint", {{"xyz", {0, 0.4}}}, false, {"constraint.xyz", "expected 3 numbers, got 2"}},
      {"/orientation", 3, false, {"orientation", "must be {", "'3'"}},
      {"/orientation", {{"rpy", {3.14, 0, 0}}, {"free_yaw", "yes"}}, false, {"orientation.free_yaw", "must be true or false"}},
      {"/options", 1, false, {"options", "must be an object", "'1'"}},
      {"/options/frobnicate", 1, false, {"options.frobnicate", "unknown option"}},
      {"/options/sampler", "sideways", false, {"options.sampler", "must be \"joint\" or \"cartesian\"", "'sideways'"}},
      {"/options/leader", "middle", false, {"options.leader", "must be \"left\" or \"right\"", "'middle'"}},
      {"/options/simplify", "yes", false, {"options.simplify", "must be true or false", "'\"yes\"'"}},
      {"/options/route_search", 1, false, {"options.route_search", "must be true or false", "'1'"}},
      {"/options/cost", "joint_space", false, {"options.cost", "must be \"c_space\" or \"arm_angle\"", "'joint_space'"}},
      {"/options/seed", -3, false, {"options.seed", "must be an integer >= 0", "'-3'"}},
      {"/options/seed", 1.5, false, {"options.seed", "must be an integer >= 0", "'1.5'"}},
      {"/options/time_limit", "10", false, {"options.time_limit", "expected a number", "'\"10\"'"}},
  };
  int k = 0;
  for (const Case& c : cases) {
    json q = ur5Query();
    const json::json_pointer ptr(c.pointer);
    if (c.erase) q.at(ptr.parent_pointer()).erase(ptr.back());
    else q[ptr] = c.value;
    const std::string file = writeJson("field_" + std::to_string(k++) + ".json", q);
    INFO(c.pointer << " = " << c.value.dump());
    std::vector<std::string> needles = c.needles;
    needles.push_back(file);
    expectBadInput(plan(file), needles);
  }
  // An orientation constraint with the joint sampler contradicts itself.
  json q = ur5Query();
  q["orientation"] = {{"rpy", {3.14159, 0, 0}}};
  q["options"]["sampler"] = "joint";
  const std::string file = writeJson("orientation_joint.json", q);
  expectBadInput(plan(file), {file, "options.sampler", "needs the cartesian sampler"});
  // Route search walks joint-space edges: it cannot keep an orientation.
  json qr = ur5Query();
  qr["options"]["sampler"] = "cartesian";
  qr["options"]["route_search"] = true;
  const std::string file_r = writeJson("route_cartesian.json", qr);
  expectBadInput(plan(file_r), {file_r, "options.route_search", "needs the joint sampler"});
}

TEST_CASE("duet plan exits 2 for a zero, negative or infinite time limit, seed, preimage count or control rate",
          "[tools][bad_input]") {
  struct Case {
    const char* option;
    std::string text;  // raw JSON number text
    std::string message;
  };
  const Case cases[] = {
      {"time_limit", "0", "must be > 0"},
      {"time_limit", "-1", "must be > 0"},
      {"time_limit", "1e999", "a number outside the range of double"},
      {"time_limit", "-1e999", "a number outside the range of double"},
      {"preimages", "0", "must be an integer in [1, 1000]"},
      {"preimages", "-2", "must be an integer in [1, 1000]"},
      {"preimages", "1001", "must be an integer in [1, 1000]"},
      {"seed", "1e999", "a number outside the range of double"},
      {"control_rate", "0", "must be > 0"},
      {"control_rate", "-1000", "must be > 0"},
      {"control_rate", "1e999", "a number outside the range of double"},
      {"control_rate", "1e9", "must be in [1, 100000] Hz"},
      {"control_rate", "0.01", "must be in [1, 100000] Hz"},
  };
  int k = 0;
  for (const Case& c : cases) {
    json q = ur5Query();
    q["options"][c.option] = 424242.5;  // placeholder replaced by the raw text
    const std::string file =
        writeText("option_" + std::to_string(k++) + ".json", replaceOnce(q.dump(1), "424242.5", c.text));
    INFO(c.option << " = " << c.text);
    expectBadInput(plan(file), {file, std::string("options.") + c.option, c.message});
  }
}

TEST_CASE("duet plan exits 2 naming the entry for an infinite number in a configuration, pose, orientation or constraint",
          "[tools][bad_input]") {
  struct Case {
    const char* pointer;
    std::string field;
  };
  const Case cases[] = {
      {"/start/left/0", "start.left[0]"},
      {"/goal/right/5", "goal.right[5]"},
      {"/constraint/xyz/1", "constraint.xyz[1]"},
      {"/orientation/rpy/2", "orientation.rpy[2]"},
      {"/goal/pose/xyz/0", "goal.pose.xyz[0]"},
      {"/goal/pose/rpy/1", "goal.pose.rpy[1]"},
  };
  int k = 0;
  for (const Case& c : cases) {
    for (const char* inf : {"1e999", "-1e999"}) {
      json q = ur5Query();
      q["constraint"] = {{"xyz", {0, 0.4, 0}}, {"rpy", {0, 0, 0}}};
      q["options"]["sampler"] = "cartesian";
      q["orientation"] = {{"rpy", {0, 0, 0}}};
      if (std::string(c.pointer).rfind("/goal/pose", 0) == 0) q["goal"] = {{"pose", {{"xyz", {0.5, 0.1, 0.4}}, {"rpy", {3.14, 0, 0}}}}};
      q[json::json_pointer(c.pointer)] = 424242.5;
      const std::string file = writeText("inf_" + std::to_string(k++) + ".json", replaceOnce(q.dump(1), "424242.5", inf));
      INFO(c.pointer << " = " << inf);
      expectBadInput(plan(file), {file, c.field, "invalid JSON: a number outside the range of double", inf});
    }
  }
}

TEST_CASE("duet plan exits 2 naming the field and the count for a configuration of the wrong length",
          "[tools][bad_input]") {
  for (int n : {1, 5, 7}) {
    json q = ur5Query();
    q["start"]["left"] = std::vector<double>(static_cast<std::size_t>(n), 0.1);
    const std::string file = writeJson("length_" + std::to_string(n) + ".json", q);
    expectBadInput(plan(file), {file, "start.left", std::to_string(n) + " values", "needs 6 joint values"});
  }
  json q = ur5Query();
  q["goal"]["right"] = std::vector<double>(17, 0.1);
  const std::string file = writeJson("length_17.json", q);
  expectBadInput(plan(file), {file, "goal.right", "more than 16 numbers"});
}

TEST_CASE("duet plan exits 2 naming the query field and the path for an unknown setup, scene or constraint name",
          "[tools][bad_input]") {
  json q = ur5Query();
  q["setup"] = "robots/setups/dual_nothing.json";
  std::string file = writeJson("unknown_setup.json", q);
  expectBadInput(plan(file), {file, "setup", "dual_nothing.json", "no such file"});
  q = ur5Query();
  q["scene"] = "no_such_scene.json";
  file = writeJson("unknown_scene.json", q);
  expectBadInput(plan(file), {file, "scene", (scratch() / "no_such_scene.json").string(), "no such file"});
  q = ur5Query();
  q["constraint"] = "T9";
  file = writeJson("unknown_constraint.json", q);
  expectBadInput(plan(file), {file, "constraint", "'T9'", "it has T1, T2, T3", "dual_ur5.json"});
}

// ---------------------------------------------------------------------------------------------------------------
// Setup files
// ---------------------------------------------------------------------------------------------------------------

TEST_CASE("duet plan exits 2 naming the setup file, the field and the value for each malformed setup",
          "[tools][bad_input]") {
  {
    json q = ur5Query();
    q["setup"] = test::sourcePath("tests/data/bad/setup_syntax_error.json");
    const std::string file = writeJson("setup_syntax_query.json", q);
    expectBadInput(plan(file), {"setup_syntax_error.json", "invalid JSON"});
  }
  struct Case {
    const char* what;
    const char* pointer;
    json value;
    bool erase;
    std::vector<std::string> needles;
  };
  const std::vector<Case> cases = {
      {"missing name", "/name", nullptr, true, {"name", "missing field"}},
      {"missing arm", "/arms/right", nullptr, true, {"arms.right", "missing field"}},
      {"unknown arm", "/arms/middle", json::object(), false, {"arms.middle", "unknown arm"}},
      {"missing urdf", "/arms/left/urdf", nullptr, true, {"arms.left.urdf", "missing field"}},
      {"wrong type", "/arms/left/base_link", 5, false, {"arms.left.base_link", "expected a string", "'5'"}},
      {"unknown ee link", "/arms/left/ee_link", "no_such_link", false, {"arms.left.urdf", "tip link", "no_such_link", "ur5.urdf"}},
      {"unknown base link", "/arms/right/base_link", "no_such_base", false, {"arms.right.urdf", "base link", "no_such_base"}},
      {"short base pose", "/arms/left/base_pose/xyz", {0, 0.4}, false, {"arms.left.base_pose.xyz", "expected 3 numbers, got 2"}},
      {"NaN (null) base pose", "/arms/right/base_pose/rpy/1", nullptr, false, {"arms.right.base_pose.rpy[1]", "finite", "'null'"}},
      {"short acceleration limits", "/arms/left/acceleration_limits", {4, 4, 4, 6, 6}, false,
       {"arms.left.acceleration_limits", "expected 6 numbers, got 5"}},
      {"zero acceleration limit", "/arms/left/acceleration_limits/2", 0.0, false, {"arms.left.acceleration_limits[2]", "must be > 0", "'0.000000'"}},
      {"negative acceleration limit", "/arms/right/acceleration_limits/4", -6.0, false,
       {"arms.right.acceleration_limits[4]", "must be > 0", "'-6.000000'"}},
      {"NaN (null) acceleration limit", "/arms/right/acceleration_limits/0", nullptr, false,
       {"arms.right.acceleration_limits[0]", "finite", "'null'"}},
      {"bad default leader", "/default_leader", "middle", false, {"default_leader", "'middle'"}},
      {"empty transforms", "/transforms", json::object(), false, {"transforms", "non-empty object"}},
      {"transform without xyz", "/transforms/T1/xyz", nullptr, true, {"transforms.T1.xyz", "missing field"}},
      {"zero gripper box", "/arms/left/gripper/0/size", {0.06, 0.0, 0.05}, false, {"arms.left.gripper[0].size", "must be > 0"}},
      {"negative held-object size", "/transforms/T1/held_object/size", {0.25, -0.55, 0.2}, false,
       {"transforms.T1.held_object.size", "must be > 0"}},
      {"unknown shape type", "/arms/right/gripper/1/type", "cone", false, {"arms.right.gripper[1].type", "'cone'"}},
  };
  int k = 0;
  for (const Case& c : cases) {
    json s = ur5Setup();
    const json::json_pointer ptr(c.pointer);
    if (c.erase) s.at(ptr.parent_pointer()).erase(ptr.back());
    else s[ptr] = c.value;
    const std::string name = "setup_" + std::to_string(k++);
    const std::string query = queryWithSetup(name, s);
    INFO(c.what);
    std::vector<std::string> needles = c.needles;
    needles.push_back((scratch() / (name + "_setup.json")).string());
    expectBadInput(plan(query), needles);
  }
  // An infinite acceleration limit (1e999: beyond the range of double).
  json s = ur5Setup();
  s["arms"]["left"]["acceleration_limits"][1] = 424242.5;
  const std::string setup = writeText("setup_inf_setup.json", replaceOnce(s.dump(1), "424242.5", "1e999"));
  json q = ur5Query();
  q["setup"] = setup;
  expectBadInput(plan(writeJson("setup_inf_query.json", q)),
                 {setup, "arms.left.acceleration_limits[1]", "outside the range of double", "'1e999'"});
}

TEST_CASE("duet plan exits 2 naming the mesh file when a gripper, held-object or URDF mesh is missing",
          "[tools][bad_input]") {
  json s = ur5Setup();
  s["arms"]["right"]["gripper"].push_back({{"name", "camera"}, {"type", "mesh"}, {"file", "meshes/camera_missing.obj"}});
  expectBadInput(plan(queryWithSetup("gripper_mesh", s)), {(scratch() / "gripper_mesh_setup.json").string(), "arms.right.gripper[3]",
                                                           (scratch() / "meshes/camera_missing.obj").string(), "cannot open mesh file"});
  s = ur5Setup();
  s["transforms"]["T1"]["held_object"] = {{"type", "mesh"}, {"file", "tray_missing.obj"}};
  expectBadInput(plan(queryWithSetup("object_mesh", s)), {(scratch() / "object_mesh_setup.json").string(),
                                                          "transforms.T1.held_object[0]", (scratch() / "tray_missing.obj").string()});
  // A URDF link with a missing mesh (tests/data/bad/missing_mesh.urdf, a two-joint arm).
  s = ur5Setup();
  for (const char* a : {"left", "right"}) {
    s["arms"][a]["urdf"] = test::sourcePath("tests/data/bad/missing_mesh.urdf");
    s["arms"][a]["acceleration_limits"] = {1, 1};
    s["arms"][a].erase("gripper");
  }
  json q = ur5Query();
  q["setup"] = writeJson("urdf_mesh_setup.json", s);
  q["start"] = {{"left", {0, 0}}, {"right", {0, 0}}};
  q["goal"] = {{"left", {0.1, 0}}, {"right", {0.1, 0}}};
  expectBadInput(plan(writeJson("urdf_mesh_query.json", q)),
                 {(scratch() / "urdf_mesh_setup.json").string(), "arms.left.urdf", "missing_mesh.urdf) link 'tool0'",
                  fs::path(test::sourcePath("tests/data/bad/meshes/no_such_mesh.obj")).lexically_normal().string()});
}

// ---------------------------------------------------------------------------------------------------------------
// URDF files (reached through a setup)
// ---------------------------------------------------------------------------------------------------------------

TEST_CASE("duet plan exits 2 naming the setup field, the URDF and its element for each malformed URDF",
          "[tools][bad_input]") {
  const std::string ur5 = slurp(test::robotsPath("urdf/ur5.urdf"));
  const std::string elbow_limit =
      R"(<limit lower="-3.141592653589793" upper="3.141592653589793" effort="150.0" velocity="3.141592653589793"/>)";
  const std::string elbow_origin = R"(<origin xyz="-0.425 0 0" rpy="0 0 0"/>)";
  struct Case {
    const char* what;
    std::string urdf;  // text, or "file:<path>"
    std::vector<std::string> needles;
  };
  const std::vector<Case> cases = {
      {"XML syntax error", "file:" + test::sourcePath("tests/data/bad/truncated.urdf"), {"malformed URDF"}},
      {"joint cycle", "file:" + test::sourcePath("tests/data/bad/joint_cycle.urdf"), {"joint_cycle.urdf"}},
      {"unknown parent link", replaceOnce(ur5, R"(<parent link="upper_arm_link"/>)", R"(<parent link="no_such_parent"/>)"),
       {"malformed URDF", "no_such_parent"}},
      {"missing limit", replaceOnce(ur5, elbow_limit, ""), {"elbow_joint"}},
      {"zero velocity limit", replaceOnce(ur5, elbow_limit, replaceOnce(elbow_limit, R"(velocity="3.141592653589793")", R"(velocity="0")")),
       {"joint 'elbow_joint'/limit/velocity", "velocity limit must be finite and > 0", "'0.000000'"}},
      {"negative velocity limit",
       replaceOnce(ur5, elbow_limit, replaceOnce(elbow_limit, R"(velocity="3.141592653589793")", R"(velocity="-2")")),
       {"joint 'elbow_joint'/limit/velocity", "'-2.000000'"}},
      {"infinite velocity limit",
       replaceOnce(ur5, elbow_limit, replaceOnce(elbow_limit, R"(velocity="3.141592653589793")", R"(velocity="inf")")),
       {"malformed URDF", "velocity value (inf) is not a valid float", "joint [elbow_joint]"}},
      {"NaN velocity limit",
       replaceOnce(ur5, elbow_limit, replaceOnce(elbow_limit, R"(velocity="3.141592653589793")", R"(velocity="nan")")),
       {"malformed URDF", "velocity value (nan) is not a valid float", "joint [elbow_joint]"}},
      {"inverted position limits", replaceOnce(ur5, elbow_limit, R"(<limit lower="1" upper="-1" effort="150.0" velocity="3.14"/>)"),
       {"joint 'elbow_joint'/limit", "lower < upper", "1.000000 .. -1.000000"}},
      {"NaN position limit", replaceOnce(ur5, elbow_limit, R"(<limit lower="nan" upper="1" effort="150.0" velocity="3.14"/>)"),
       {"malformed URDF", "lower value (nan) is not a valid float", "joint [elbow_joint]"}},
      {"infinite position limit", replaceOnce(ur5, elbow_limit, R"(<limit lower="-inf" upper="1" effort="150.0" velocity="3.14"/>)"),
       {"malformed URDF", "lower value (-inf) is not a valid float", "joint [elbow_joint]"}},
      {"NaN joint origin", replaceOnce(ur5, elbow_origin, R"(<origin xyz="nan 0 0" rpy="0 0 0"/>)"),
       {"malformed URDF", "Unable to parse component [nan]", "joint [elbow_joint]"}},
      {"infinite joint origin", replaceOnce(ur5, elbow_origin, R"(<origin xyz="-0.425 inf 0" rpy="0 0 0"/>)"),
       {"malformed URDF", "Unable to parse component [inf]", "joint [elbow_joint]"}},
      {"zero joint axis", replaceOnce(ur5, R"(<child link="forearm_link"/>
    <origin xyz="-0.425 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>)", R"(<child link="forearm_link"/>
    <origin xyz="-0.425 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 0"/>)"),
       {"joint 'elbow_joint'/axis", "non-zero"}},
      {"non-positive collision radius", replaceOnce(ur5, R"(<sphere radius="0.08"/>)", R"(<sphere radius="-0.08"/>)"),
       {"link 'shoulder_link'/collision[0]/sphere/radius", "-0.080000"}},
  };
  int k = 0;
  for (const Case& c : cases) {
    INFO(c.what);
    const std::string urdf = c.urdf.rfind("file:", 0) == 0 ? c.urdf.substr(5) : writeText("urdf_" + std::to_string(k) + ".urdf", c.urdf);
    json s = ur5Setup();
    s["arms"]["left"]["urdf"] = urdf;
    const std::string name = "urdf_" + std::to_string(k++);
    std::vector<std::string> needles = c.needles;
    needles.push_back((scratch() / (name + "_setup.json")).string());  // the setup file
    needles.push_back("arms.left.urdf");                                // its field
    needles.push_back(urdf);                                            // the URDF file
    expectBadInput(plan(queryWithSetup(name, s)), needles);
  }
}

// ---------------------------------------------------------------------------------------------------------------
// Scene files
// ---------------------------------------------------------------------------------------------------------------

TEST_CASE("duet plan exits 2 naming the scene file, the field and the value for each malformed scene",
          "[tools][bad_input]") {
  json q = ur5Query();
  q["scene"] = test::sourcePath("tests/data/bad/scene_syntax_error.json");
  expectBadInput(plan(writeJson("scene_syntax_query.json", q)), {"scene_syntax_error.json", "invalid JSON"});
  struct Case {
    const char* what;
    json obstacle;
    std::vector<std::string> needles;
  };
  const std::vector<Case> cases = {
      {"negative radius", {{"name", "x"}, {"type", "sphere"}, {"radius", -0.1}}, {"radius", "-0.1"}},
      {"NaN (null) pose", {{"name", "x"}, {"type", "sphere"}, {"radius", 0.1}, {"pose", {{"xyz", {0, nullptr, 0}}}}},
       {"pose.xyz[1]", "null"}},
      {"unknown type", {{"name", "x"}, {"type", "cone"}, {"radius", 0.1}}, {"type", "cone"}},
      {"missing mesh", {{"name", "x"}, {"type", "mesh"}, {"file", "no_such_obstacle.obj"}}, {"file", "no_such_obstacle.obj"}},
      {"short box size", {{"name", "x"}, {"type", "box"}, {"size", {0.1, 0.2}}}, {"size", "expected 3 numbers, got 2"}},
      {"missing radius", {{"name", "x"}, {"type", "sphere"}}, {"radius", "missing field"}},
      {"duplicate name", {{"name", "table"}, {"type", "sphere"}, {"radius", 0.1}}, {"name", "table"}},
  };
  int k = 0;
  for (const Case& c : cases) {
    json sc = readJson(test::robotsPath("scenes/ur5_sparse.json"));
    sc["obstacles"].push_back(c.obstacle);
    const std::string scene = writeJson("scene_" + std::to_string(k) + ".json", sc);
    q = ur5Query();
    q["scene"] = scene;
    INFO(c.what);
    std::vector<std::string> needles = c.needles;
    needles.push_back(scene);
    needles.push_back("obstacles[" + std::to_string(sc["obstacles"].size() - 1) + "]");
    expectBadInput(plan(writeJson("scene_query_" + std::to_string(k++) + ".json", q)), needles);
  }
  // An infinite obstacle position.
  json sc = readJson(test::robotsPath("scenes/ur5_sparse.json"));
  sc["obstacles"][1]["pose"]["xyz"][2] = 424242.5;
  const std::string scene = writeText("scene_inf.json", replaceOnce(sc.dump(1), "424242.5", "-1e999"));
  q = ur5Query();
  q["scene"] = scene;
  expectBadInput(plan(writeJson("scene_inf_query.json", q)),
                 {scene, "obstacles[1].pose.xyz[2]", "outside the range of double", "'-1e999'"});
}

// ---------------------------------------------------------------------------------------------------------------
// Endpoints that are not valid states (planner statuses, exit 2)
// ---------------------------------------------------------------------------------------------------------------

TEST_CASE("duet plan exits 2 naming the joint, the value and the limits for a start or goal outside the joint limits",
          "[tools][bad_input]") {
  json q = ur5Query();
  q["start"]["left"][2] = 3.5;  // elbow_joint, limits +-pi
  std::string file = writeJson("start_limits.json", q);
  CliRun r = plan(file);
  expectBadInput(r, {file, "(invalid start)", "start: left[2] (left/elbow_joint) = 3.5 is outside its limits [-3.14159, 3.14159]"});
  q = ur5Query();
  q["goal"]["right"][0] = -7.0;  // shoulder_pan_joint, limits +-2 pi
  file = writeJson("goal_limits.json", q);
  expectBadInput(plan(file), {file, "(invalid goal)", "goal: right[0] (right/shoulder_pan_joint) = -7 is outside its limits"});
}

TEST_CASE("duet plan exits 2 naming the colliding pair for a start or goal configuration in collision",
          "[tools][bad_input]") {
  // A small sphere inside the held object of one endpoint (checked clear of the other endpoint).
  json q = ur5Query();
  q["scene"] = sceneWithBlocker("blocker_start.json", heldObjectCentre(q["start"]), 0.03);
  REQUIRE(statusIn(q["scene"].get<std::string>(), q["start"]) == StateStatus::kCollision);
  std::string file = writeJson("start_collision.json", q);
  expectBadInput(plan(file), {file, "(invalid start)", "start: configuration is in collision: object vs scene/blocker"});
  q = ur5Query();
  q["scene"] = sceneWithBlocker("blocker_goal.json", heldObjectCentre(q["goal"]), 0.03);
  REQUIRE(statusIn(q["scene"].get<std::string>(), q["start"]) == StateStatus::kValid);
  REQUIRE(statusIn(q["scene"].get<std::string>(), q["goal"]) == StateStatus::kCollision);
  file = writeJson("goal_collision.json", q);
  expectBadInput(plan(file), {file, "(invalid goal)", "goal: configuration is in collision: object vs scene/blocker"});
}

TEST_CASE("duet plan exits 2 with the residual for a start configuration that breaks the relative-pose constraint",
          "[tools][bad_input]") {
  json q = ur5Query();
  q["start"]["right"][0] = q["start"]["right"][0].get<double>() + 0.2;
  const std::string file = writeJson("start_constraint.json", q);
  expectBadInput(plan(file), {file, "(invalid start)", "start: configuration violates the relative-pose constraint (residual"});
}

TEST_CASE("duet plan exits 2 with the angle for a start pose or configuration that contradicts the absolute orientation",
          "[tools][bad_input]") {
  const json rec = platformQuery("dual_ur5", "ur5_sparse", "T1");
  const json tool = rec.at("start").at("leader_tool");
  json q = ur5Query();
  q["start"] = {{"pose", tool}};
  q["orientation"] = {{"rpy", {tool["rpy"][0].get<double>() + 0.3, tool["rpy"][1], tool["rpy"][2]}}};
  std::string file = writeJson("orientation_pose.json", q);
  CliRun r = plan(file);
  expectBadInput(r, {file, "(invalid input)", "start: pose violates the absolute orientation constraint by 0.3"});
  // The same orientation against the start configuration (whose tool has the recorded orientation).
  q = ur5Query();
  q["orientation"] = {{"rpy", {tool["rpy"][0].get<double>() + 0.3, tool["rpy"][1], tool["rpy"][2]}}};
  file = writeJson("orientation_configuration.json", q);
  expectBadInput(plan(file), {file, "(invalid input)", "start: configuration violates the absolute orientation constraint by 0.3"});
}

// ---------------------------------------------------------------------------------------------------------------
// Planning outcomes (exit 1) and the goal equal to the start (exit 0)
// ---------------------------------------------------------------------------------------------------------------

TEST_CASE("duet plan exits 1 with no valid goal preimage naming the pose for an unreachable goal pose",
          "[tools][bad_input]") {
  json q = ur5Query();
  q["goal"] = {{"pose", {{"xyz", {5.0, 0.0, 0.3}}, {"rpy", {3.14159, 0, 0}}}}};
  const CliRun r = plan(writeJson("goal_unreachable.json", q));
  INFO(r.out << r.err);
  CHECK(r.code == 1);
  CHECK_THAT(r.out, Catch::Contains("planning failed (no valid goal preimage: goal: the leader (left arm) cannot reach "
                                    "the pose at xyz (5, 0, 0.3))"));
  // stderr names the query field that holds the pose, and its value.
  CHECK_THAT(r.err, Catch::Contains("goal_unreachable.json: goal.pose: no valid goal preimage: the leader (left arm) "
                                    "cannot reach the pose at xyz (5, 0, 0.3)"));
  CHECK_THAT(r.err, Catch::Contains("(value '{\"xyz\": [5, 0, 0.3], \"rpy\": [3.14159, 0, 0]}')"));
  // The same for the start.
  q = ur5Query();
  q["start"] = {{"pose", {{"xyz", {0.0, -4.0, 0.3}}, {"rpy", {3.14159, 0, 0}}}}};
  const CliRun s = plan(writeJson("start_unreachable.json", q));
  INFO(s.out << s.err);
  CHECK(s.code == 1);
  CHECK_THAT(s.err, Catch::Contains("start_unreachable.json: start.pose: no valid start preimage: "));
  CHECK_THAT(s.err, Catch::Contains("xyz (0, -4, 0.3)"));
}

TEST_CASE("duet plan exits 1 with the rejection counts for a goal pose whose every preimage collides",
          "[tools][bad_input]") {
  const json rec = platformQuery("dual_ur5", "ur5_sparse", "T1");
  json q = ur5Query();
  q["goal"] = {{"pose", rec.at("goal").at("leader_tool")}};
  q["scene"] = sceneWithBlocker("blocker_goal_pose.json", heldObjectCentre(ur5Query()["goal"]), 0.03);
  REQUIRE(statusIn(q["scene"].get<std::string>(), ur5Query()["start"]) == StateStatus::kValid);
  const CliRun r = plan(writeJson("goal_pose_collision.json", q));
  INFO(r.out << r.err);
  CHECK(r.code == 1);
  CHECK_THAT(r.out, Catch::Contains("no valid goal preimage: goal: "));
  CHECK_THAT(r.out, Catch::Contains("leader preimages, none valid"));
  CHECK_THAT(r.out, Catch::Contains("collision "));
  CHECK_THAT(r.out, !Catch::Contains("collision 0)"));
}

TEST_CASE("duet plan exits 1 with the timeout status on an unsolvable query and writes no trajectory",
          "[tools][bad_input]") {
  const json src = readJson(test::sourcePath("tests/data/bad/unsolvable_two_windows.json"));
  json q = src;
  q["scene"] = test::sourcePath("tests/data/bad/ur5_two_windows.json");
  q["options"]["time_limit"] = 0.2;
  const fs::path out = scratch() / "unsolvable_out";
  const CliRun r = runDuet({"plan", writeJson("unsolvable.json", q), "--out", out.string()});
  INFO(r.out << r.err);
  CHECK(r.code == 1);
  CHECK_THAT(r.out, Catch::Contains("status:        planning failed (timeout)"));
  CHECK_FALSE(fs::exists(out / "trajectory.csv"));
}

TEST_CASE("duet plan exits 1 with retiming failed naming the duration and the sample cap for tiny positive limits",
          "[tools][bad_input]") {
  // 1e-6 rad/s^2: a trajectory of thousands of seconds, refused by the sample cap before any storage is
  // allocated; 1e-9: the same, or (depending on the path) the retimer's LPs become numerically infeasible.
  // Both are retiming failures that point at the limits.
  const std::pair<double, const char*> cases[] = {{1e-6, "exceed max_samples = 600000"}, {1e-9, "retiming failed ("}};
  for (const auto& [limit, needle] : cases) {
    json setup = ur5Setup();
    for (const char* a : {"left", "right"}) setup["arms"][a]["acceleration_limits"] = {limit, limit, limit, limit, limit, limit};
    json q = ur5Query();
    const json rec = platformQuery("dual_ur5", "ur5_sparse", "T1");
    q["start"] = {{"pose", rec.at("start").at("leader_tool")}};
    q["goal"] = {{"pose", rec.at("goal").at("leader_tool")}};
    q["setup"] = writeJson("tiny_limits_setup.json", setup);
    q["options"]["time_limit"] = 5.0 * test::kTimeScale;
    // No shortcutting: its wall-clock budget would make the path, and with it the failure, depend on the load.
    q["options"]["simplify"] = false;
    const fs::path out = scratch() / "tiny_limits_out";
    const CliRun r = runDuet({"plan", writeJson("tiny_limits_query.json", q), "--out", out.string()});
    INFO("limit " << limit << "\n" << r.out << r.err);
    CHECK(r.code == 1);
    CHECK_THAT(r.out, Catch::Contains("retiming failed"));
    CHECK_THAT(r.out, Catch::Contains(needle));
    CHECK_THAT(r.out, Catch::Contains("check the velocity and acceleration limits"));
    CHECK_FALSE(fs::exists(out / "trajectory.csv"));
  }
}

TEST_CASE("duet plan of a goal equal to the start writes a verified zero-length trajectory of one sample",
          "[tools][bad_input]") {
  for (const bool as_pose : {false, true}) {
    json q = ur5Query();
    if (as_pose) {
      const json tool = platformQuery("dual_ur5", "ur5_sparse", "T1").at("start").at("leader_tool");
      q["start"] = {{"pose", tool}};
    }
    q["goal"] = q["start"];
    const fs::path out = scratch() / (as_pose ? "same_pose_out" : "same_out");
    const CliRun r = runDuet({"plan", writeJson("same.json", q), "--out", out.string()});
    INFO(r.out << r.err);
    REQUIRE(r.code == 0);
    const json t = readJson((out / "trajectory.json").string());
    CHECK(t.at("status") == "verified");
    CHECK(t.at("duration_s").get<double>() == 0.0);
    REQUIRE(t.at("time").size() == 1);
    CHECK(t.at("positions").size() == 1);
    CHECK(t.at("max_residual_position_m").get<double>() <= 1e-10);
    for (const auto& v : t.at("velocities").at(0)) CHECK(v.get<double>() == 0.0);
    if (!as_pose) {
      // The one sample is the start itself (left then right).
      const json& row = t.at("positions").at(0);
      for (int i = 0; i < 6; ++i) {
        CHECK(row[static_cast<std::size_t>(i)].get<double>() == Approx(q["start"]["left"][static_cast<std::size_t>(i)].get<double>()).margin(1e-9));
        CHECK(row[static_cast<std::size_t>(6 + i)].get<double>() == Approx(q["start"]["right"][static_cast<std::size_t>(i)].get<double>()).margin(1e-9));
      }
    }
  }
}

// ---------------------------------------------------------------------------------------------------------------
// Library inputs that a file cannot express (NaN, settings), checked on the API
// ---------------------------------------------------------------------------------------------------------------

TEST_CASE("a NaN or infinite start configuration or pose gets an invalid status naming the entry", "[engine][bad_input]") {
  const Problem& p = ur5Problem();
  const json q = ur5Query();
  const Endpoint good = Endpoint::configuration(toVector(q["start"]["left"]), toVector(q["start"]["right"]));
  const Endpoint goal = Endpoint::configuration(toVector(q["goal"]["left"]), toVector(q["goal"]["right"]));
  RrtConnectPlanner planner(p.system, PlannerSettings{});
  for (const double bad : {kNaN, kInf, -kInf}) {
    Endpoint e = good;
    e.q_right[3] = bad;
    const PlanResult r = planner.plan(e, goal);
    CHECK(r.status == PlanStatus::kInvalidStart);
    CHECK_THAT(r.message, Catch::Contains("start: right[3] (right/wrist_1_joint) = ") && Catch::Contains("is not a finite number"));
    Eigen::Isometry3d X = p.setup->arm(Arm::kLeft).toolPose(good.q_left);
    X.translation().y() = bad;
    const PlanResult rp = planner.plan(goal, Endpoint::pose(X));
    CHECK(rp.status == PlanStatus::kInvalidInput);
    CHECK_THAT(rp.message, Catch::Contains("goal: pose is not a finite rigid transform (entry (1, 3) = "));
  }
}

TEST_CASE("non-finite, zero or out-of-range planner settings get invalid input naming the setting", "[engine][bad_input]") {
  const Problem& p = ur5Problem();
  const json q = ur5Query();
  const Endpoint start = Endpoint::configuration(toVector(q["start"]["left"]), toVector(q["start"]["right"]));
  const Endpoint goal = Endpoint::configuration(toVector(q["goal"]["left"]), toVector(q["goal"]["right"]));
  struct Case {
    const char* what;
    void (*apply)(PlannerSettings&);
    const char* message;
  };
  const Case cases[] = {
      {"zero time limit", [](PlannerSettings& s) { s.time_limit = 0.0; }, "settings: time_limit = 0 s must be finite and > 0"},
      {"negative time limit", [](PlannerSettings& s) { s.time_limit = -1.0; }, "settings: time_limit = -1 s"},
      {"NaN time limit", [](PlannerSettings& s) { s.time_limit = kNaN; }, "settings: time_limit = nan s"},
      {"infinite time limit", [](PlannerSettings& s) { s.time_limit = kInf; }, "settings: time_limit = inf s"},
      {"NaN range", [](PlannerSettings& s) { s.range = kNaN; }, "settings: range = nan"},
      {"zero Cartesian range", [](PlannerSettings& s) { s.cartesian_range = 0.0; }, "settings: cartesian_range = 0"},
      {"goal bias above 1", [](PlannerSettings& s) { s.goal_bias = 1.5; }, "settings: goal_bias = 1.5 must be in [0, 1]"},
      {"NaN goal bias", [](PlannerSettings& s) { s.goal_bias = kNaN; }, "settings: goal_bias = nan"},
      {"preimage count 0", [](PlannerSettings& s) { s.max_preimages = 0; }, "settings: max_preimages = 0 must be >= 1"},
      {"zero joint step", [](PlannerSettings& s) { s.interpolation.joint_step = 0.0; }, "settings: interpolation steps (0,"},
      {"infinite Cartesian step", [](PlannerSettings& s) { s.interpolation.cartesian_step = kInf; }, "settings: interpolation steps"},
      {"negative jump ratio", [](PlannerSettings& s) { s.interpolation.jump_ratio = -1.0; }, "settings: interpolation jump_ratio"},
      {"orientation with the joint sampler",
       [](PlannerSettings& s) { s.orientation.enabled = true; }, "settings: an absolute orientation constraint needs the cartesian sampler"},
      {"NaN orientation",
       [](PlannerSettings& s) {
         s.sampler = SamplerMode::kCartesian;
         s.orientation.enabled = true;
         s.orientation.R_WT(1, 1) = kNaN;
       },
       "settings: orientation.R_WT is not a finite rotation matrix"},
      {"non-rotation orientation",
       [](PlannerSettings& s) {
         s.sampler = SamplerMode::kCartesian;
         s.orientation.enabled = true;
         s.orientation.R_WT *= 2.0;
       },
       "settings: orientation.R_WT is not a finite rotation matrix"},
  };
  for (const Case& c : cases) {
    INFO(c.what);
    PlannerSettings s;
    c.apply(s);
    RrtConnectPlanner planner(p.system, s);
    const PlanResult r = planner.plan(start, goal);
    CHECK(r.status == PlanStatus::kInvalidInput);
    CHECK_THAT(r.message, Catch::StartsWith(c.message));
    // The same through the endpoint-set entry point.
    const PlanResult r2 = planner.plan(std::vector<VectorX>{p.system->fromLeftRight(start.q_left, start.q_right)},
                                       std::vector<VectorX>{p.system->fromLeftRight(goal.q_left, goal.q_right)});
    CHECK(r2.status == PlanStatus::kInvalidInput);
    CHECK_THAT(r2.message, Catch::StartsWith(c.message));
    // And the pipeline reports the planner's status.
    PipelineSettings ps;
    ps.planner = s;
    Pipeline pipe(p, ps);
    const PipelineResult pr = pipe.run(start, goal);
    CHECK(pr.status == PipelineStatus::kPlanningFailed);
    CHECK(pr.plan.status == PlanStatus::kInvalidInput);
  }
}

TEST_CASE("a time limit beyond the clock's range is cut to a finite deadline instead of overflowing", "[engine][bad_input]") {
  const Problem& p = ur5Problem();
  const json q = ur5Query();
  PlannerSettings s;
  s.time_limit = 1e300;
  s.max_iterations = 3;
  s.component_check = false;  // its ends are in different components: the search must run for the deadline to matter
  RrtConnectPlanner planner(p.system, s);
  const PlanResult r = planner.plan(Endpoint::configuration(toVector(q["start"]["left"]), toVector(q["start"]["right"])),
                                    Endpoint::configuration(toVector(q["goal"]["left"]), toVector(q["goal"]["right"])));
  CHECK(r.status != PlanStatus::kTimeout);
  CHECK(r.stats.iterations >= 1);
}

TEST_CASE("a NaN explicit relative transform is a load error and a NaN acceleration limit is an invalid argument",
          "[engine][bad_input]") {
  ProblemSpec spec;
  spec.setup_file = test::robotsPath("setups/dual_ur5.json");
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translation().x() = kNaN;
  spec.explicit_X_LR = X;
  const auto loaded = loadProblem(spec);
  REQUIRE_FALSE(loaded.ok());
  CHECK(loaded.error().field == "explicit_X_LR");
  Eigen::Isometry3d S = Eigen::Isometry3d::Identity();
  S.linear() *= 0.5;  // not a rotation
  spec.explicit_X_LR = S;
  CHECK_FALSE(loadProblem(spec).ok());
  RobotModel m = *ur5Problem().setup->arm(Arm::kLeft).model;
  for (const double bad : {kNaN, kInf, 0.0, -1.0}) {
    VectorX a = VectorX::Constant(6, 1.0);
    a[2] = bad;
    CHECK_THROWS_AS(m.setAccelerationLimits(a), std::invalid_argument);
  }
}

// ---------------------------------------------------------------------------------------------------------------
// The command line and the other subcommands
// ---------------------------------------------------------------------------------------------------------------

TEST_CASE("duet plan suggests the nearest known name for a mistyped query, pose, orientation or setup field",
          "[tools][bad_input]") {
  struct Case {
    const char* pointer;
    json value;
    std::vector<std::string> needles;
  };
  const std::vector<Case> cases = {
      {"/scnee", "x", {"scnee: unknown field (expected setup, scene,", "did you mean 'scene'?"}},
      {"/options/time_limt", 3, {"options.time_limt: unknown option (expected seed, time_limit,", "did you mean 'time_limit'?"}},
      {"/options/control_rat", 500, {"options.control_rat", "did you mean 'control_rate'?"}},
      {"/goal", {{"pose", {{"xzy", {0.5, 0.1, 0.4}}}}}, {"goal.pose.xzy: unknown pose field (expected xyz, rpy)", "did you mean 'xyz'?"}},
      {"/start/lfet", {0, 0, 0, 0, 0, 0}, {"start.lfet: unknown endpoint field (expected left, right or pose)", "did you mean 'left'?"}},
      {"/orientation", {{"rpy", {3.14159, 0, 0}}, {"free_yw", true}},
       {"orientation.free_yw: unknown orientation field (expected rpy or free_yaw)", "did you mean 'free_yaw'?"}},
      {"/constraint", {{"xyz", {0, 0.4, 0}}, {"rp", {0, 0, 0}}}, {"constraint.rp: unknown constraint field", "did you mean 'rpy'?"}},
      // Nothing near: the known names but no guess.
      {"/frobnicate", 1, {"frobnicate: unknown field (expected setup, scene, constraint, start, goal, orientation, options or "
                          "description)"}},
  };
  int k = 0;
  for (const Case& c : cases) {
    json q = ur5Query();
    q[json::json_pointer(c.pointer)] = c.value;
    if (std::string(c.pointer) == "/orientation") q["options"]["sampler"] = "cartesian";
    const std::string file = writeJson("typo_" + std::to_string(k++) + ".json", q);
    INFO(c.pointer << " = " << c.value.dump());
    std::vector<std::string> needles = c.needles;
    needles.push_back(file);
    const CliRun r = plan(file);
    expectBadInput(r, needles);
    if (std::string(c.pointer) == "/frobnicate") CHECK_THAT(r.err, !Catch::Contains("did you mean"));
  }
  // A setup with a mistyped arm.
  json setup = ur5Setup();
  setup["arms"]["rigth"] = setup["arms"]["right"];
  const std::string file = queryWithSetup("typo_arm", setup);
  expectBadInput(plan(file), {"typo_arm_setup.json", "arms.rigth: unknown arm (expected left and right)", "did you mean 'right'?"});
}

TEST_CASE("duet names the subcommands and the nearest one for a mistyped or missing subcommand", "[tools][bad_input]") {
  struct Case {
    std::vector<std::string> args;
    std::vector<std::string> needles;
  };
  const std::vector<Case> cases = {
      {{"plna", "q.json"}, {"'plna' is not a subcommand of duet (its subcommands are plan, demo, bench and gen-queries)",
                            "did you mean 'plan'?"}},
      {{"bench", "platfroms", "--quick"},
       {"'platfroms' is not a subcommand of duet bench (its subcommands are iiwa-shelves, platforms and merge)",
        "did you mean 'platforms'?"}},
      {{"gen-querys"}, {"did you mean 'gen-queries'?"}},
      {{"xyzzy"}, {"'xyzzy' is not a subcommand of duet"}},
      {{}, {"duet needs a subcommand: plan, demo, bench or gen-queries"}},
      {{"bench"}, {"duet bench needs a subcommand: iiwa-shelves, platforms or merge"}},
  };
  for (const Case& c : cases) {
    const CliRun r = runDuet(c.args);
    INFO("args: " << (c.args.empty() ? std::string() : c.args[0]) << "\nstderr: " << r.err);
    CHECK(r.code == 2);
    for (const auto& n : c.needles) CHECK_THAT(r.err, Catch::Contains(n));
    if (c.args.size() == 1 && c.args[0] == "xyzzy") CHECK_THAT(r.err, !Catch::Contains("did you mean"));
  }
  // A correct subcommand still parses (its own missing argument is CLI11's error).
  const CliRun help = runDuet({"bench", "--help"});
  CHECK(help.code == 0);
  CHECK_THAT(help.out, Catch::Contains("merge"));
}

TEST_CASE("bench platforms exits 2 naming the filter when an --only filter matches no cell", "[tools][bad_input]") {
  const std::string queries = test::robotsPath("queries/platforms.json");
  struct Case {
    std::string only;
    std::vector<std::string> needles;
  };
  const std::vector<Case> cases = {
      {"ur6", {"--only: 'ur6' matches no cell of " + queries, "platforms kinova_gen3 and ur5", "did you mean 'ur5'?"}},
      {"ur5,gen4", {"--only: 'gen4' matches no cell", "did you mean 'gen3'?"}},
      {"sprase/T1", {"--only: 'sprase/T1' matches no cell"}},
      {",", {"--only: no cell filter in ','"}},
  };
  for (const Case& c : cases) {
    const fs::path json_out = scratch() / "only.json";
    fs::remove(json_out);
    const CliRun r = runDuet({"bench", "platforms", "--quick", "--only", c.only, "--json", json_out.string()});
    INFO("--only " << c.only << "\nstderr: " << r.err);
    CHECK(r.code == 2);
    for (const auto& n : c.needles) CHECK_THAT(r.err, Catch::Contains(n));
    CHECK_FALSE(fs::exists(json_out));  // refused before running anything
  }
}

TEST_CASE("duet plan blames the control rate, not the limits, when only the rate makes a trajectory too long to sample",
          "[tools][bad_input]") {
  // Slow arms (0.05 rad/s^2): a trajectory of tens of seconds, tens of thousands of samples at 1 kHz, millions at
  // 100 kHz (above the 600 000-sample cap).
  json setup = ur5Setup();
  for (const char* a : {"left", "right"}) setup["arms"][a]["acceleration_limits"] = {0.05, 0.05, 0.05, 0.05, 0.05, 0.05};
  json q = ur5Query();
  const json rec = platformQuery("dual_ur5", "ur5_sparse", "T1");
  q["start"] = {{"pose", rec.at("start").at("leader_tool")}};
  q["goal"] = {{"pose", rec.at("goal").at("leader_tool")}};
  q["setup"] = writeJson("slow_arms_setup.json", setup);
  q["options"]["time_limit"] = 5.0 * test::kTimeScale;
  q["options"]["simplify"] = false;  // a path independent of the load
  q["options"]["control_rate"] = 100000;
  const std::string file = writeJson("fast_rate_query.json", q);
  const CliRun r = plan(file);
  INFO(r.out << r.err);
  CHECK(r.code == 1);
  CHECK_THAT(r.out, Catch::Contains("retiming failed (the retimed trajectory lasts "));
  CHECK_THAT(r.out, Catch::Contains("samples at 100000 Hz exceed max_samples = 600000; the control rate is too high for "
                                    "a trajectory this long: at most "));
  CHECK_THAT(r.out, !Catch::Contains("check the velocity and acceleration limits"));
  CHECK_THAT(r.err, Catch::Contains(file + ": options.control_rate: "));
  CHECK_THAT(r.err, Catch::Contains("(value '100000')"));
}

TEST_CASE("bench merge exits 2 naming the file and what is wrong for shard outputs that do not make one run",
          "[tools][bad_input]") {
  auto shardJson = [](const std::string& shard, int query) {
    return json{{"benchmark", "platforms"}, {"shard", shard}, {"time_limit_s", 10.0}, {"quick", true},
                {"cells", {{{"platform", "ur5"}, {"scene", "none"}, {"constraint", "T1"}, {"collect_time_s", 1.0},
                            {"runs", {{{"query", query}, {"outcome", "verified"}, {"status", "verified"},
                                       {"t_plan_s", 0.1}, {"t_pipe_s", 0.2}, {"length", 3.0}}}}}}}};
  };
  const std::string s0 = writeJson("merge_s0.json", shardJson("0/2", 0));
  const std::string s1 = writeJson("merge_s1.json", shardJson("1/2", 1));
  const std::string out = (scratch() / "merge_out.json").string();
  {  // The well-formed pair merges.
    const CliRun r = runDuet({"bench", "merge", s0, s1, "--json", out});
    INFO(r.err);
    CHECK(r.code == 0);
    const json m = readJson(out);
    CHECK(m.at("cells").at(0).at("n") == 2);
    CHECK(m.at("cells").at(0).at("collect_time_s") == 2.0);
  }
  json other_limit = shardJson("1/2", 1);
  other_limit["time_limit_s"] = 20.0;
  json other_clearance = shardJson("1/2", 1);
  other_clearance["clearance_m"] = 0.01;
  json no_shard = shardJson("1/2", 1);
  no_shard.erase("shard");
  json bad_query = shardJson("1/2", 1);
  bad_query["cells"][0]["runs"][0]["query"] = "one";
  json verified_without_length = shardJson("1/2", 1);
  verified_without_length["cells"][0]["runs"][0]["length"] = nullptr;
  json other_cell = shardJson("1/2", 1);
  other_cell["cells"][0]["constraint"] = "T2";
  const std::string three = writeJson("merge_s1_of_3.json", shardJson("1/3", 1));
  const std::string dup = writeJson("merge_dup_query.json", shardJson("1/2", 0));
  const std::string log_dir = (scratch() / "merge_logs").string();
  fs::create_directories(log_dir);
  const std::string truncated = writeText("merge_logs/cell.log", "duet version 0.1.0\nExperiment cell\nRunning on h\n");
  struct Case {
    std::vector<std::string> args;
    std::vector<std::string> needles;
  };
  const std::vector<Case> cases = {
      {{s0, "--json", out}, {"JSON results: shard 1/2 missing"}},
      {{s0, s0, s1, "--json", out}, {s0 + ": shard: '0/2' is also given by " + s0}},
      {{s0, three, "--json", out}, {three + ": shard: '1/3' is not a shard of the same run as " + s0}},
      {{s0, writeJson("merge_limit.json", other_limit), "--json", out}, {"merge_limit.json: time_limit_s: differs from " + s0}},
      {{s0, writeJson("merge_clearance.json", other_clearance), "--json", out},
       {"merge_clearance.json: clearance_m: differs from " + s0, "(value '0.01' there 'null')"}},
      {{s0, writeJson("merge_no_shard.json", no_shard), "--json", out}, {"merge_no_shard.json: shard: missing field"}},
      {{s0, writeJson("merge_bad_query.json", bad_query), "--json", out},
       {"merge_bad_query.json: cells[0].runs[0].query: expected an integer >= 0", "'\"one\"'"}},
      {{s0, writeJson("merge_null_length.json", verified_without_length), "--json", out},
       {"merge_null_length.json: cells[0].runs[0].length: a verified run needs a number"}},
      {{s0, writeJson("merge_other_cell.json", other_cell), "--json", out}, {"no cell ur5/none/T1"}},
      {{s0, dup, "--json", out}, {dup + ": cell ur5/none/T1, duet: query 0 is also in " + s0}},
      {{writeText("merge_array.json", "[1, 2]"), "--json", out}, {"merge_array.json", "expected the JSON results of duet bench platforms"}},
      {{writeText("merge_not_json.json", "{"), "--json", out}, {"merge_not_json.json", "invalid JSON"}},
      {{s0, s1}, {"nothing to write: give --json F and/or --ompl-log DIR"}},
      {{s0, s1, "--ompl-log", log_dir + "_out"}, {s0 + ": JSON results among the inputs but no --json output"}},
      {{(scratch() / "no_such_shard.json").string(), "--json", out}, {"no_such_shard.json: no such file or directory"}},
      {{log_dir, "--ompl-log", log_dir + "_out"}, {"cell.log:3: the log ends where"}},
  };
  for (const Case& c : cases) {
    std::vector<std::string> args = {"bench", "merge"};
    args.insert(args.end(), c.args.begin(), c.args.end());
    const CliRun r = runDuet(args);
    INFO("inputs: " << c.args.front() << "\nstderr: " << r.err);
    CHECK(r.code == 2);
    CHECK_THAT(r.err, Catch::Contains("duet: bench merge: "));
    for (const auto& n : c.needles) CHECK_THAT(r.err, Catch::Contains(n));
  }
}

TEST_CASE("duet plan exits 2 naming the setup file, the map's field and the value for each bad controller joint name map",
          "[tools][bad_input]") {
  struct Case {
    const char* what;
    const char* arm;
    json map;
    std::vector<std::string> needles;
  };
  const std::vector<Case> cases = {
      {"not an object", "left", json::array({"a", "b"}), {"arms.left.controller_joint_names", "expected an object", "'[\"a\",\"b\"]'"}},
      {"unknown URDF joint", "right", {{"elbow_jiont", "r_elbow"}},
       {"arms.right.controller_joint_names.elbow_jiont", "not a movable joint of the arm's chain", "shoulder_pan_joint",
        "did you mean 'elbow_joint'?", "'elbow_jiont'"}},
      {"a fixed joint", "left", {{"wrist_3-flange", "tip"}}, {"arms.left.controller_joint_names.wrist_3-flange", "not a movable joint"}},
      {"number for a name", "left", {{"wrist_1_joint", 7}}, {"arms.left.controller_joint_names.wrist_1_joint", "expected a string", "'7'"}},
      {"null for a name", "right", {{"wrist_2_joint", nullptr}}, {"arms.right.controller_joint_names.wrist_2_joint", "expected a string", "'null'"}},
      {"empty name", "left", {{"elbow_joint", ""}}, {"arms.left.controller_joint_names.elbow_joint", "must not be empty"}},
      {"two joints, one name", "left", {{"elbow_joint", "j"}, {"wrist_1_joint", "j"}},
       {"arms.left.controller_joint_names", "two joints would have the same controller name: elbow_joint and wrist_1_joint", "'j'"}},
      {"a name taken by an unmapped joint", "right", {{"shoulder_pan_joint", "elbow_joint"}},
       {"arms.right.controller_joint_names", "same controller name: shoulder_pan_joint and elbow_joint", "'elbow_joint'"}},
  };
  int k = 0;
  for (const Case& c : cases) {
    json s = ur5Setup();
    s["arms"][c.arm]["controller_joint_names"] = c.map;
    const std::string name = "names_" + std::to_string(k++);
    INFO(c.what);
    std::vector<std::string> needles = c.needles;
    needles.push_back((scratch() / (name + "_setup.json")).string());
    expectBadInput(plan(queryWithSetup(name, s)), needles);
  }
}

TEST_CASE("duet plan exits 2 for ROS 2 and CSV name options that contradict each other or the setup", "[tools][bad_input]") {
  const std::string out = (scratch() / "out_names").string();
  // A waypoint rate without the ROS 2 files it shapes.
  const std::string q = writeJson("names_rate_query.json", ur5Query());
  CliRun r = runDuet({"plan", q, "--out", out, "--waypoint-rate", "50"});
  expectBadInput(r, {"--waypoint-rate", "--format ros2", "'50'"});
  // Bad option values (CLI11's checks).
  CHECK(runDuet({"plan", q, "--out", out, "--format", "ros3"}).code == 2);
  CHECK(runDuet({"plan", q, "--out", out, "--format", "ros2", "--waypoint-rate", "-1"}).code == 2);
  CHECK(runDuet({"plan", q, "--out", out, "--csv-names", "both"}).code == 2);
  // Controller names both arms share cannot head one CSV: named before anything is written.
  // Every joint prefixed per arm but the elbows, which both arms' controllers call "elbow".
  json s = ur5Setup();
  for (const char* arm : {"left", "right"}) {
    json map = json::object();
    for (const char* j : {"shoulder_pan_joint", "shoulder_lift_joint", "wrist_1_joint", "wrist_2_joint", "wrist_3_joint"})
      map[j] = std::string(arm) + "_" + j;
    map["elbow_joint"] = "elbow";
    s["arms"][arm]["controller_joint_names"] = map;
  }
  const std::string query = queryWithSetup("names_shared", s);
  r = runDuet({"plan", query, "--out", out, "--csv-names", "controller"});
  expectBadInput(r, {(scratch() / "names_shared_setup.json").string(), "arms.right.controller_joint_names", "distinct across the arms",
                     "'elbow'"});
  CHECK_THAT(r.out, !Catch::Contains("planner:"));  // refused before planning
  CHECK_FALSE(fs::exists(fs::path(out) / "trajectory.csv"));
  // The same setup is fine for everything else (the arms' controllers are separate): it plans (exit 0, or 1
  // should the loaded machine time it out), never a bad-input exit.
  r = runDuet({"plan", query, "--out", out});
  INFO(r.err);
  CHECK(r.code != 2);
  CHECK_THAT(r.err, !Catch::Contains("controller_joint_names"));
}
