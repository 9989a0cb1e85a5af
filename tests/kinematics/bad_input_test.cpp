#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "duet/kinematics/setup.hpp"
#include "test_paths.hpp"

using namespace duet;

namespace {

const char* kGoodUrdf = R"(<?xml version="1.0"?>
<robot name="two_link">
  <link name="base"/><link name="l1"/><link name="l2"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" velocity="1" effort="1"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/>
    <origin xyz="0.3 0 0" rpy="0 0 0"/><axis xyz="0 1 0"/><limit lower="-1" upper="1" velocity="1" effort="1"/></joint>
</robot>)";

std::string replaceAll(std::string s, const std::string& from, const std::string& to) {
  for (std::size_t p = s.find(from); p != std::string::npos; p = s.find(from, p + to.size())) s.replace(p, from.size(), to);
  return s;
}

LoadError urdfError(const std::string& xml, const std::string& base = "base", const std::string& tip = "l2") {
  auto m = RobotModel::fromUrdfString(xml, base, tip, "test.urdf", ".");
  REQUIRE_FALSE(m.ok());
  return m.error();
}

std::string writeTemp(const std::string& name, const std::string& text) {
  const auto dir = std::filesystem::temp_directory_path() / "duet_bad_input";
  std::filesystem::create_directories(dir);
  const auto path = dir / name;
  std::ofstream(path) << text;
  return path.string();
}

nlohmann::json minimalSetup() {
  const std::string urdf = test::robotsPath("urdf/ur5.urdf");
  nlohmann::json arm = {{"urdf", urdf}, {"base_link", "base_link"}, {"ee_link", "tool0"},
                        {"base_pose", {{"xyz", {0, 0, 0}}, {"rpy", {0, 0, 0}}}},
                        {"acceleration_limits", {1, 1, 1, 1, 1, 1}}};
  nlohmann::json right = arm;
  right["base_pose"]["xyz"] = {0, 0.8, 0};
  return {{"name", "t"}, {"arms", {{"left", arm}, {"right", right}}},
          {"transforms", {{"T1", {{"xyz", {0, 0.8, 0}}, {"rpy", {0, 0, 0}}}}}}};
}

LoadError setupError(const nlohmann::json& j, const std::string& name) {
  auto s = loadBimanualSetup(writeTemp(name, j.dump()));
  REQUIRE_FALSE(s.ok());
  return s.error();
}

}  // namespace

TEST_CASE("a well-formed URDF string loads with its joints in chain order") {
  auto m = RobotModel::fromUrdfString(kGoodUrdf, "base", "l2", "test.urdf", ".");
  REQUIRE(m.ok());
  REQUIRE(m.value().dof() == 2);
  CHECK(m.value().joints()[1].name == "j2");
}

TEST_CASE("a malformed URDF gives an error naming the file") {
  const LoadError e = urdfError("<robot name='x'><link name='a'>");
  CHECK(e.file == "test.urdf");
  CHECK_THAT(e.describe(), Catch::Contains("malformed URDF"));
}

TEST_CASE("a missing base or tip link gives an error naming the link") {
  const LoadError e = urdfError(kGoodUrdf, "base", "l9");
  CHECK(e.field == "tip link");
  CHECK(e.value == "l9");
  const LoadError e2 = urdfError(kGoodUrdf, "nope", "l2");
  CHECK(e2.value == "nope");
}

TEST_CASE("a tip that is not below the base is rejected") {
  const LoadError e = urdfError(kGoodUrdf, "l2", "l1");
  CHECK_THAT(e.message, Catch::Contains("not below"));
}

TEST_CASE("a joint cycle is rejected with an error, never a hang") {
  std::string xml = kGoodUrdf;
  xml = replaceAll(xml, "</robot>",
                   R"(<joint name="j3" type="fixed"><parent link="l2"/><child link="base"/></joint></robot>)");
  const LoadError e = urdfError(xml);
  CHECK_FALSE(e.describe().empty());
  CHECK(e.file == "test.urdf");
}

TEST_CASE("a NaN in a joint origin gives an error naming the joint") {
  const std::string xml = replaceAll(kGoodUrdf, "xyz=\"0.3 0 0\"", "xyz=\"nan 0 0\"");
  const LoadError e = urdfError(xml);
  CHECK_THAT(e.describe(), Catch::Contains("j2"));
}

TEST_CASE("a zero velocity limit or inverted position limits are rejected") {
  const LoadError e = urdfError(replaceAll(kGoodUrdf, "lower=\"-1\" upper=\"1\" velocity=\"1\" effort=\"1\"/></joint>\n</robot>",
                                           "lower=\"1\" upper=\"-1\" velocity=\"1\" effort=\"1\"/></joint>\n</robot>"));
  CHECK(e.field == "joint 'j2'/limit");
  const LoadError e2 = urdfError(replaceAll(kGoodUrdf, "velocity=\"1\"", "velocity=\"0\""));
  CHECK_THAT(e2.field, Catch::Contains("velocity"));
}

TEST_CASE("a missing URDF file is reported by path") {
  auto m = RobotModel::fromUrdfFile("/nonexistent/robot.urdf", "a", "b");
  REQUIRE_FALSE(m.ok());
  CHECK(m.error().file == "/nonexistent/robot.urdf");
}

TEST_CASE("a minimal setup file loads") {
  auto s = loadBimanualSetup(writeTemp("ok.json", minimalSetup().dump()));
  if (!s.ok()) FAIL(s.error().describe());
  CHECK(s.value().transforms.size() == 1);
  CHECK(s.value().arm(Arm::kRight).X_WB.translation().y() == Approx(0.8));
}

TEST_CASE("a setup with a missing field names the field") {
  auto j = minimalSetup();
  j["arms"]["left"].erase("ee_link");
  const LoadError e = setupError(j, "missing.json");
  CHECK(e.field == "arms.left.ee_link");
  CHECK(e.message == "missing field");
  CHECK_THAT(e.file, Catch::EndsWith("missing.json"));
}

TEST_CASE("a setup with a wrong-length vector names the field and the value") {
  auto j = minimalSetup();
  j["arms"]["right"]["acceleration_limits"] = {1, 2, 3};
  const LoadError e = setupError(j, "short.json");
  CHECK(e.field == "arms.right.acceleration_limits");
  CHECK(e.value == "[1,2,3]");
  auto j2 = minimalSetup();
  j2["transforms"]["T1"]["xyz"] = {0, 1};
  CHECK(setupError(j2, "short2.json").field == "transforms.T1.xyz");
}

TEST_CASE("a setup naming an unknown end-effector link names the link") {
  auto j = minimalSetup();
  j["arms"]["left"]["ee_link"] = "no_such_link";
  const LoadError e = setupError(j, "eelink.json");
  CHECK(e.field == "arms.left.urdf");
  CHECK_THAT(e.message, Catch::Contains("no_such_link"));
}

TEST_CASE("a setup with a null (serialized NaN) or non-numeric entry is rejected") {
  auto j = minimalSetup();
  j["arms"]["left"]["base_pose"]["xyz"] = {0, nullptr, 0};
  CHECK(setupError(j, "nan.json").field == "arms.left.base_pose.xyz[1]");
  auto j2 = minimalSetup();
  j2["arms"]["left"]["acceleration_limits"][2] = -1.0;
  CHECK(setupError(j2, "neg.json").field == "arms.left.acceleration_limits[2]");
  auto j3 = minimalSetup();
  j3["default_leader"] = "middle";
  CHECK(setupError(j3, "leader.json").value == "middle");
}

TEST_CASE("a setup file that is not JSON is reported") {
  auto s = loadBimanualSetup(writeTemp("broken.json", "{ \"name\": "));
  REQUIRE_FALSE(s.ok());
  CHECK_THAT(s.error().message, Catch::Contains("invalid JSON"));
}

TEST_CASE("a setup's controller joint names map URDF joints, keep the URDF names elsewhere and must be distinct") {
  // Without a map: the URDF names, in chain order.
  auto plain = loadBimanualSetup(writeTemp("names_none.json", minimalSetup().dump()));
  REQUIRE(plain.ok());
  const std::vector<std::string> urdf = {"shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint",
                                         "wrist_1_joint",      "wrist_2_joint",       "wrist_3_joint"};
  CHECK(plain.value().arm(Arm::kLeft).controller_joint_names == urdf);
  // A partial map on one arm: mapped joints renamed, others kept, the other arm untouched.
  auto j = minimalSetup();
  j["arms"]["right"]["controller_joint_names"] = {{"elbow_joint", "r_elbow"}, {"shoulder_pan_joint", "r_pan"}};
  auto mapped = loadBimanualSetup(writeTemp("names_partial.json", j.dump()));
  if (!mapped.ok()) FAIL(mapped.error().describe());
  const auto& names = mapped.value().arm(Arm::kRight).controller_joint_names;
  REQUIRE(names.size() == 6);
  CHECK(names[0] == "r_pan");
  CHECK(names[1] == "shoulder_lift_joint");
  CHECK(names[2] == "r_elbow");
  CHECK(mapped.value().arm(Arm::kLeft).controller_joint_names == urdf);
  // Two joints swapped by the map are distinct: fine.
  j["arms"]["right"]["controller_joint_names"] = {{"elbow_joint", "wrist_1_joint"}, {"wrist_1_joint", "elbow_joint"}};
  CHECK(loadBimanualSetup(writeTemp("names_swap.json", j.dump())).ok());
  // Errors name the file, the field and the value.
  j["arms"]["right"]["controller_joint_names"] = {{"elbow_jiont", "x"}};
  LoadError e = setupError(j, "names_unknown.json");
  CHECK(e.field == "arms.right.controller_joint_names.elbow_jiont");
  CHECK(e.value == "elbow_jiont");
  CHECK_THAT(e.message, Catch::Contains("did you mean 'elbow_joint'?"));
  CHECK_THAT(e.file, Catch::EndsWith("names_unknown.json"));
  j["arms"]["right"]["controller_joint_names"] = {{"elbow_joint", "x"}, {"wrist_2_joint", "x"}};
  e = setupError(j, "names_dup.json");
  CHECK(e.field == "arms.right.controller_joint_names");
  CHECK(e.value == "x");
  j["arms"]["left"]["controller_joint_names"] = {{"elbow_joint", true}};
  e = setupError(j, "names_bool.json");
  CHECK(e.field == "arms.left.controller_joint_names.elbow_joint");
  CHECK(e.value == "true");
  j["arms"]["left"]["controller_joint_names"] = "left_";
  e = setupError(j, "names_string.json");
  CHECK(e.field == "arms.left.controller_joint_names");
  // The shipped dual_gen3 maps every joint to ros2_kortex-style prefixed names.
  auto gen3 = loadBimanualSetup(test::robotsPath("setups/dual_gen3.json"));
  REQUIRE(gen3.ok());
  CHECK(gen3.value().arm(Arm::kLeft).controller_joint_names.front() == "left_joint_1");
  CHECK(gen3.value().arm(Arm::kRight).controller_joint_names.back() == "right_joint_7");
}
