#include <catch2/catch.hpp>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

#include "../../tools/duet/query.hpp"
#include "duet/engine/components.hpp"
#include "test_paths.hpp"

using namespace duet;
using namespace duet::cli;

namespace {

std::string tempDir(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() / ("duet_cli_test_" + name);
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir.string();
}

std::string robotsDir() { return test::robotsPath(""); }

std::string writeQuery(const std::string& dir, const std::string& name, const nlohmann::json& j) {
  const std::string path = (std::filesystem::path(dir) / name).string();
  std::ofstream(path) << j.dump(1);
  return path;
}

nlohmann::json iiwaQueryJson() {
  std::ifstream in(test::robotsPath("queries/iiwa_top_middle.json"));
  return nlohmann::json::parse(in);
}

std::vector<std::string> splitCsv(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream ss(line);
  std::string cell;
  while (std::getline(ss, cell, ',')) out.push_back(cell);
  return out;
}

}  // namespace

TEST_CASE("a bad query field gives an error naming the file, the field and the value") {
  const std::string dir = tempDir("bad");
  struct Case {
    const char* pointer;  // JSON pointer to change
    nlohmann::json value;
    const char* field;    // expected field in the error
  };
  const Case cases[] = {
      {"/options/sampler", "sideways", "options.sampler"},
      {"/options/seed", -3, "options.seed"},
      {"/options/time_limit", 0.0, "options.time_limit"},
      {"/options/leader", "middle", "options.leader"},
      {"/options/simplify", "yes", "options.simplify"},
      {"/options/preimages", 0, "options.preimages"},
      {"/options/frobnicate", 1, "options.frobnicate"},
      {"/start/left", "not a vector", "start.left"},
      {"/goal/right/2", "x", "goal.right[2]"},
      {"/constraint", 7, "constraint"},
      {"/setup", 3, "setup"},
      {"/extra", 1, "extra"},
  };
  for (const Case& c : cases) {
    nlohmann::json j = iiwaQueryJson();
    j[nlohmann::json::json_pointer(c.pointer)] = c.value;
    const std::string path = writeQuery(dir, "q.json", j);
    const auto q = parseQuery(path, robotsDir());
    INFO(c.pointer);
    REQUIRE_FALSE(q.ok());
    CHECK(q.error().file == path);
    CHECK(q.error().field == c.field);
    CHECK(q.error().describe().find(c.field) != std::string::npos);
  }
  // A missing endpoint names it.
  nlohmann::json j = iiwaQueryJson();
  j.erase("goal");
  auto q = parseQuery(writeQuery(dir, "q.json", j), robotsDir());
  REQUIRE_FALSE(q.ok());
  CHECK(q.error().field.find("goal") != std::string::npos);
  // Wrong joint counts are found against the setup.
  for (int n : {1, 6, 8}) {
    j = iiwaQueryJson();
    j["start"]["right"] = std::vector<double>(static_cast<std::size_t>(n), 0.1);
    q = parseQuery(writeQuery(dir, "q.json", j), robotsDir());
    REQUIRE(q.ok());
    const auto p = makeProblem(q.value());
    REQUIRE_FALSE(p.ok());
    CHECK(p.error().field == "start.right");
    CHECK(p.error().value == std::to_string(n) + " values");
  }
  // The program's plan logic returns exit code 2 for bad input and names the field.
  j = iiwaQueryJson();
  j["options"]["sampler"] = "sideways";
  std::ostringstream out, err;
  CHECK(runPlan(writeQuery(dir, "q.json", j), PlanOptions{dir, false, "", true}, robotsDir(), out, err) == kExitBadInput);
  CHECK(err.str().find("options.sampler") != std::string::npos);
  CHECK(runPlan(dir + "/missing.json", PlanOptions{dir, false, "", true}, robotsDir(), out, err) == kExitBadInput);
}

TEST_CASE("query paths starting with robots/ resolve against the robots directory, others against the query file") {
  JsonReader rd("/some/where/q.json");
  CHECK(resolveQueryPath(rd, "robots/setups/x.json", "/opt/robots") == "/opt/robots/setups/x.json");
  CHECK(resolveQueryPath(rd, "x.json", "/opt/robots") == "/some/where/x.json");
  CHECK(resolveQueryPath(rd, "/abs/x.json", "/opt/robots") == "/abs/x.json");
  const auto q = parseQuery(test::robotsPath("queries/demo_tray.json"), robotsDir());
  REQUIRE(q.ok());
  CHECK(std::filesystem::exists(q.value().setup_file));
  CHECK(std::filesystem::exists(q.value().scene_file));
  CHECK(q.value().start.is_pose);
  CHECK(q.value().constraint == "T2");
}

TEST_CASE("duet plan of an iiwa query writes a verified trajectory whose CSV and JSON agree") {
  const std::string dir = tempDir("plan");
  std::ostringstream out, err;
  const int code = runPlan(test::robotsPath("queries/iiwa_top_middle.json"), PlanOptions{dir, false, "", true},
                           robotsDir(), out, err);
  INFO(out.str() << err.str());
  REQUIRE(code == kExitOk);
  CHECK(out.str().find("verified") != std::string::npos);

  std::ifstream jin(dir + "/trajectory.json");
  const nlohmann::json j = nlohmann::json::parse(jin);
  CHECK(j.at("format") == "duet-trajectory-1");
  CHECK(j.at("status") == "verified");
  const auto& names = j.at("joint_names");
  REQUIRE(names.size() == 14);
  for (std::size_t i = 0; i < 14; ++i)
    CHECK(names[i].get<std::string>().rfind(i < 7 ? "left/" : "right/", 0) == 0);
  const auto& time = j.at("time");
  const auto& pos = j.at("positions");
  REQUIRE(time.size() >= 2);
  REQUIRE(pos.size() == time.size());
  CHECK(time.back().get<double>() == Approx(j.at("duration_s").get<double>()).margin(1e-12));
  CHECK(j.at("max_residual_position_m").get<double>() <= 1e-10);

  std::ifstream cin(dir + "/trajectory.csv");
  std::string line;
  REQUIRE(std::getline(cin, line));
  const auto header = splitCsv(line);
  REQUIRE(header.size() == 15);
  CHECK(header[0] == "time");
  for (std::size_t i = 0; i < 14; ++i) CHECK(header[i + 1] == names[i].get<std::string>());
  std::size_t rows = 0;
  std::mt19937 rng(5);
  double last_time = -1;
  while (std::getline(cin, line)) {
    const auto cells = splitCsv(line);
    REQUIRE(cells.size() == 15);
    last_time = std::stod(cells[0]);
    CHECK(last_time == time[rows].get<double>());  // %.17g round-trips exactly
    if (rng() % 50 == 0)
      for (std::size_t i = 0; i < 14; ++i) CHECK(std::stod(cells[i + 1]) == pos[rows][i].get<double>());
    ++rows;
  }
  CHECK(rows == time.size());
  CHECK(last_time == Approx(j.at("duration_s").get<double>()).margin(1e-12));
}

TEST_CASE("the viewer page embeds the data with every < escaped in place of the placeholder") {
  const std::string tpl = "<html><script>window.DUET_VIEWER_DATA = /*DUET_VIEWER_DATA*/null;</script></html>";
  const nlohmann::json data = {{"bodies", nlohmann::json::array()}, {"summary", {{"setup", "</script><b>"}}}};
  const std::string page = fillViewerTemplate(tpl, data);
  CHECK(page.find("/*DUET_VIEWER_DATA*/") == std::string::npos);
  CHECK(page.find("</script><b>") == std::string::npos);
  CHECK(page.find("\\u003c/script>\\u003cb>") != std::string::npos);
  const auto a = page.find("= ") + 2, b = page.rfind(";</script>");
  CHECK(nlohmann::json::parse(page.substr(a, b - a)) == data);
  CHECK(fillViewerTemplate("no placeholder", data).empty());
}

TEST_CASE("exports list joints left then right whichever arm leads") {
  for (Arm leader : {Arm::kLeft, Arm::kRight}) {
    ProblemSpec spec;
    spec.setup_file = test::robotsPath("setups/dual_gen3.json");
    spec.transform = "T2";
    spec.leader = leader;
    spec.scene_file = test::robotsPath("scenes/gen3_none.json");
    const auto p = loadProblem(spec);
    if (!p.ok()) FAIL(p.error().describe());
    const BimanualSystem& sys = *p.value().system;
    const auto names = leftRightJointNames(sys);
    const auto order = leftRightOrder(sys);
    REQUIRE(names.size() == 14);
    for (std::size_t i = 0; i < 14; ++i) CHECK(names[i].rfind(i < 7 ? "left/" : "right/", 0) == 0);
    // The order maps a full state onto (q_left, q_right).
    std::mt19937_64 rng(static_cast<std::uint64_t>(index(leader)) + 3);
    for (int trial = 0; trial < 20; ++trial) {
      VectorX q(14), ql, qr;
      for (int i = 0; i < 14; ++i) q[i] = std::uniform_real_distribution<double>(-2, 2)(rng);
      sys.toLeftRight(q, ql, qr);
      for (int i = 0; i < 7; ++i) {
        CHECK(q[order[static_cast<std::size_t>(i)]] == ql[i]);
        CHECK(q[order[static_cast<std::size_t>(7 + i)]] == qr[i]);
      }
    }
    SampledTrajectory tr;
    tr.time = {0.0, 0.5, 1.0};
    tr.q = Eigen::MatrixXd::Random(14, 3);
    const std::string csv = trajectoryCsv(sys, tr);
    CHECK(std::count(csv.begin(), csv.end(), '\n') == 4);
    CHECK(csv.rfind("time,left/", 0) == 0);
  }
}

TEST_CASE("duet plan with route search on the iiwa shelves verifies and reports the route found in the 8-D measure") {
  const std::string dir = tempDir("route");
  std::ifstream qin(test::robotsPath("queries/iiwa_top_middle.json"));
  nlohmann::json q = nlohmann::json::parse(qin);
  q["options"]["route_search"] = true;
  q["options"]["cost"] = "arm_angle";
  const std::string file = dir + "/route_query.json";
  std::ofstream(file) << q.dump(1);
  std::ostringstream out, err;
  const int code = runPlan(file, PlanOptions{dir, false, "", true}, robotsDir(), out, err);
  INFO(out.str() << err.str());
  REQUIRE(code == kExitOk);
  std::ifstream jin(dir + "/trajectory.json");
  const nlohmann::json j = nlohmann::json::parse(jin);
  CHECK(j.at("status") == "verified");
  const auto& rs = j.at("route_search");
  CHECK(rs.at("cost") == "arm_angle");
  CHECK(rs.at("padded") == true);
  // Route search has a 1 s wall-clock budget: under the sanitizers (kTimeScale > 1) it may run out first.
  if (test::kTimeScale == 1.0 || rs.at("status") != "time_limit") {
    CHECK(rs.at("status") == "improved");
    CHECK(rs.at("cost_found").get<double>() < rs.at("initial_cost").get<double>());
  }
  CHECK(j.at("times_s").at("route").get<double>() > 0.0);
}

TEST_CASE("the demo query plans with the cartesian sampler and holds the tray level along the path (docs/cli.md)") {
  const auto q = parseQuery(test::robotsPath("queries/demo_tray.json"), robotsDir());
  REQUIRE(q.ok());
  const Query& query = q.value();
  CHECK(query.sampler == SamplerMode::kCartesian);
  REQUIRE(query.orientation.enabled);
  CHECK(query.orientation.free_yaw);
  const auto p = makeProblem(query);
  REQUIRE(p.ok());
  Pipeline pipe(p.value(), makeSettings(query));
  const PipelineResult r = pipe.run(makeEndpoint(query.start), makeEndpoint(query.goal));
  INFO(r.message);
  REQUIRE(r.status == PipelineStatus::kVerified);
  const BimanualSystem& sys = *p.value().system;
  double path_violation = 0, sample_violation = 0;
  for (const VectorX& s : r.path)
    path_violation = std::max(path_violation, query.orientation.violation(sys.leaderToolPose(s.head(sys.leaderDof())).linear()));
  for (int k = 0; k < r.trajectory.size(); ++k) {
    const VectorX s = r.trajectory.q.col(k);
    sample_violation = std::max(sample_violation, query.orientation.violation(sys.leaderToolPose(s.head(sys.leaderDof())).linear()));
  }
  INFO("orientation violation: path " << path_violation << " rad, samples " << sample_violation << " rad");
  // Exact at the path states (every planner state holds it); the spline between them leaves ~1e-4 rad.
  CHECK(path_violation < 1e-6);
  CHECK(sample_violation < 1e-3);
}

TEST_CASE("every query option is accepted with a valid value, and an unknown one lists them all") {
  const std::string dir = tempDir("options");
  const nlohmann::json options = {{"seed", 3},          {"time_limit", 2.5},  {"sampler", "joint"},  {"preimages", 8},
                                  {"leader", "right"},  {"simplify", false},  {"tighten", true},     {"route_search", true},
                                  {"cost", "arm_angle"}, {"clearance", 0.01}, {"control_rate", 500}};
  nlohmann::json j = iiwaQueryJson();
  j["options"] = options;
  const auto q = parseQuery(writeQuery(dir, "all_options.json", j), robotsDir());
  INFO((q.ok() ? std::string() : q.error().describe()));
  REQUIRE(q.ok());
  CHECK(q.value().seed == 3);
  CHECK(q.value().control_rate == 500);
  j["options"] = {{"frobnicate", 1}};
  const auto bad = parseQuery(writeQuery(dir, "unknown_option.json", j), robotsDir());
  REQUIRE_FALSE(bad.ok());
  for (const auto& [name, value] : options.items()) {
    INFO(name);
    CHECK(bad.error().message.find(name) != std::string::npos);
  }
}

namespace {

/// A ROS 2 file of `duet plan --format ros2`: its comment header and the message (the rest, parsed as JSON).
struct Ros2File {
  std::string header, text;
  nlohmann::json msg;
};

Ros2File readRos2(const std::string& path) {
  std::ifstream in(path);
  REQUIRE(in);
  Ros2File f;
  std::string line, body;
  while (std::getline(in, line)) {
    f.text += line + "\n";
    if (!line.empty() && line[0] == '#') f.header += line + "\n";
    else body += line + "\n";
  }
  f.msg = nlohmann::json::parse(body);
  return f;
}

double rosTime(const nlohmann::json& d) { return d.at("sec").get<double>() + d.at("nanosec").get<double>() * 1e-9; }

/// Every number token of the text has a '.', so YAML 1.1 readers take it as a float ("1e-05" would be a string);
/// integers are allowed only as the sec/nanosec fields.
void checkYamlFloats(const std::string& body) {
  std::size_t k = 0;
  while ((k = body.find("\"positions\": [", k)) != std::string::npos) {
    const std::size_t end = body.find("\"time_from_start\"", k);
    REQUIRE(end != std::string::npos);
    std::string token;
    for (std::size_t i = k + 13; i < end; ++i) {
      const char c = body[i];
      const bool digit = std::isdigit(static_cast<unsigned char>(c)) != 0;
      if (token.empty() ? digit || c == '-' : digit || c == '.' || c == 'e' || c == 'E' || c == '-' || c == '+') {
        token += c;
      } else if (!token.empty()) {
        INFO(token);
        CHECK(token.find('.') != std::string::npos);
        token.clear();
      }
    }
    k = end;
  }
}

}  // namespace

TEST_CASE("duet plan --format ros2 writes one JointTrajectory per arm with the setup's controller names and the verified samples") {
  const std::string dir = tempDir("ros2");
  PlanOptions opt{dir, false, "", true};
  opt.ros2 = true;
  opt.csv_names = CsvNames::kController;
  std::ostringstream out, err;
  const int code = runPlan(test::robotsPath("queries/demo_tray.json"), opt, robotsDir(), out, err);
  INFO(out.str() << err.str());
  REQUIRE(code == kExitOk);
  std::ifstream jin(dir + "/trajectory.json");
  const nlohmann::json j = nlohmann::json::parse(jin);
  const auto& time = j.at("time");
  const auto& pos = j.at("positions");
  const auto& vel = j.at("velocities");
  const auto& acc = j.at("accelerations");
  REQUIRE(time.size() > 10);
  // trajectory.json keeps the URDF names and adds the controller names (dual_gen3 maps every joint).
  REQUIRE(j.at("controller_joint_names").size() == 14);
  CHECK(j.at("joint_names")[0] == "left/joint_1");
  CHECK(j.at("controller_joint_names")[0] == "left_joint_1");
  CHECK(j.at("controller_joint_names")[13] == "right_joint_7");
  // The CSV asked for controller names carries them, the same values.
  std::ifstream cin(dir + "/trajectory.csv");
  std::string header;
  std::getline(cin, header);
  const auto cols = splitCsv(header);
  REQUIRE(cols.size() == 15);
  CHECK(cols[1] == "left_joint_1");
  CHECK(cols[8] == "right_joint_1");

  for (int arm = 0; arm < 2; ++arm) {
    const std::string name = arm == 0 ? "left" : "right";
    INFO(name);
    const Ros2File f = readRos2(dir + "/trajectory_" + name + ".ros2.yaml");
    CHECK_THAT(f.header, Catch::Contains("trajectory_msgs/msg/JointTrajectory"));
    CHECK_THAT(f.header, Catch::Contains("dense, every control sample"));
    CHECK_THAT(f.header, Catch::Contains("status verified"));
    const auto& m = f.msg;
    REQUIRE(m.at("joint_names").size() == 7);
    for (int i = 0; i < 7; ++i) CHECK(m.at("joint_names")[static_cast<std::size_t>(i)] == name + "_joint_" + std::to_string(i + 1));
    CHECK(m.at("header").at("frame_id") == "");
    const auto& pts = m.at("points");
    REQUIRE(pts.size() == time.size());
    double last = -1.0;
    for (std::size_t k = 0; k < pts.size(); ++k) {
      const auto& p = pts[k];
      REQUIRE(p.at("positions").size() == 7);
      REQUIRE(p.at("velocities").size() == 7);
      REQUIRE(p.at("accelerations").size() == 7);
      const auto& d = p.at("time_from_start");
      REQUIRE(d.at("nanosec").get<long long>() >= 0);
      REQUIRE(d.at("nanosec").get<long long>() < 1000000000LL);
      const double t = rosTime(d);
      REQUIRE(t > last);
      last = t;
      CHECK(std::abs(t - (time[k].get<double>() - time[0].get<double>())) <= 0.6e-9);
      for (std::size_t i = 0; i < 7; ++i) {
        const std::size_t c = static_cast<std::size_t>(7 * arm) + i;
        REQUIRE(p.at("positions")[i].get<double>() == pos[k][c].get<double>());  // bit for bit
        REQUIRE(p.at("velocities")[i].get<double>() == vel[k][c].get<double>());
        REQUIRE(p.at("accelerations")[i].get<double>() == acc[k][c].get<double>());
      }
    }
    // At rest at both ends.
    for (std::size_t i = 0; i < 7; ++i) CHECK(std::abs(pts.back().at("velocities")[i].get<double>()) < 1e-9);
    checkYamlFloats(f.text);
  }

  // Sparse: 20 Hz points, each one of the verified samples, with what holds between them stated.
  const std::string sdir = tempDir("ros2_sparse");
  PlanOptions sopt{sdir, false, "", true};
  sopt.ros2 = true;
  sopt.waypoint_rate = 20.0;
  std::ostringstream sout, serr;
  REQUIRE(runPlan(test::robotsPath("queries/demo_tray.json"), sopt, robotsDir(), sout, serr) == kExitOk);
  CHECK_THAT(sout.str(), Catch::Contains("waypoints:"));
  const Ros2File f = readRos2(sdir + "/trajectory_left.ros2.yaml");
  CHECK_THAT(f.header, Catch::Contains("sparse"));
  CHECK_THAT(f.header, Catch::Contains("Between points only the verified samples hold"));
  CHECK_THAT(f.header, Catch::Contains("not checked"));
  // Compared with this run's own dense samples: two runs agree bit for bit only while no wall-clock cap
  // binds, and under a sanitizer build the shortcut cap does.
  std::ifstream sjin(sdir + "/trajectory.json");
  const nlohmann::json sj = nlohmann::json::parse(sjin);
  const auto& stime = sj.at("time");
  const auto& spos = sj.at("positions");
  const auto& pts = f.msg.at("points");
  const double duration = stime.back().get<double>() - stime.front().get<double>();
  CHECK(static_cast<double>(pts.size()) >= std::floor(duration * 20.0));
  CHECK(static_cast<double>(pts.size()) <= std::ceil(duration * 20.0) + 1.0);
  CHECK(pts.size() < stime.size() / 10);
  CHECK(rosTime(pts.back().at("time_from_start")) == Approx(duration).margin(1e-9));
  std::size_t k = 0;
  double last = -1.0;
  for (const auto& p : pts) {
    const double t = rosTime(p.at("time_from_start"));
    REQUIRE(t > last);
    last = t;
    while (k < stime.size() && std::abs(stime[k].get<double>() - stime[0].get<double>() - t) > 0.6e-9) ++k;
    REQUIRE(k < stime.size());  // the point is at a sample time ...
    for (std::size_t i = 0; i < 7; ++i) REQUIRE(p.at("positions")[i].get<double>() == spos[k][i].get<double>());  // ... and is it
  }
}

TEST_CASE("sparse waypoints report how far the controller's quintic between them strays from the verified samples") {
  auto q = parseQuery(test::robotsPath("queries/demo_tray.json"), robotsDir());
  REQUIRE(q.ok());
  auto p = makeProblem(q.value());
  REQUIRE(p.ok());
  const BimanualSystem& sys = *p.value().system;
  const int n = sys.dof();
  // Samples of one quintic per joint at 1 kHz: the quintic through any two of them is the quintic itself.
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-0.3, 0.3);
  SampledTrajectory tr;
  const int count = 1001;
  tr.q.resize(n, count);
  tr.qd.resize(n, count);
  tr.qdd.resize(n, count);
  Eigen::MatrixXd c(n, 6);
  for (int i = 0; i < n; ++i)
    for (int d = 0; d < 6; ++d) c(i, d) = u(rng);
  auto fill = [&](double bend) {
    tr.time.clear();
    for (int k = 0; k < count; ++k) {
      const double t = k * 1e-3;
      tr.time.push_back(t);
      for (int i = 0; i < n; ++i) {
        double v = 0, dv = 0, ddv = 0;
        for (int d = 5; d >= 0; --d) v = v * t + c(i, d);
        for (int d = 5; d >= 1; --d) dv = dv * t + d * c(i, d);
        for (int d = 5; d >= 2; --d) ddv = ddv * t + d * (d - 1) * c(i, d);
        tr.q(i, k) = v + bend * std::sin(40.0 * t);  // a wiggle no quintic through 20 Hz points follows
        tr.qd(i, k) = dv + bend * 40.0 * std::cos(40.0 * t);
        tr.qdd(i, k) = ddv - bend * 1600.0 * std::sin(40.0 * t);
      }
    }
  };
  fill(0.0);
  const WaypointSelection dense = selectWaypoints(sys, tr, 0.0);
  CHECK(dense.samples.size() == static_cast<std::size_t>(count));
  CHECK(dense.max_deviation == 0.0);
  const WaypointSelection above = selectWaypoints(sys, tr, 5000.0);  // above the control rate: every sample
  CHECK(above.samples.size() == static_cast<std::size_t>(count));
  const WaypointSelection exact = selectWaypoints(sys, tr, 20.0);
  REQUIRE(exact.samples.size() == 21);
  for (std::size_t w = 0; w < exact.samples.size(); ++w) CHECK(exact.samples[w] == static_cast<int>(50 * w));
  CHECK(exact.max_deviation < 1e-11);
  CHECK(exact.max_residual_position > 0.0);  // these states are off the constraint: the residual is measured
  fill(0.01);
  const WaypointSelection off = selectWaypoints(sys, tr, 20.0);
  CHECK(off.max_deviation > 1e-6);
  CHECK(off.max_deviation < 1e-3);
  CHECK(off.max_deviation_joint >= 0);
  CHECK(off.max_deviation_time > 0.0);
  // A rate that does not divide the control rate takes the nearest samples, first and last included.
  const WaypointSelection odd = selectWaypoints(sys, tr, 30.0);
  CHECK(odd.samples.front() == 0);
  CHECK(odd.samples.back() == count - 1);
  for (std::size_t w = 1; w + 1 < odd.samples.size(); ++w) CHECK(std::abs(odd.samples[w] * 1e-3 - static_cast<double>(w) / 30.0) <= 0.5e-3 + 1e-12);
}

TEST_CASE("ROS 2 durations carry whole seconds and nanoseconds below one second") {
  CHECK(rosDuration(0.0).sec == 0);
  CHECK(rosDuration(0.0).nanosec == 0u);
  CHECK(rosDuration(0.001).sec == 0);
  CHECK(rosDuration(0.001).nanosec == 1000000u);
  CHECK(rosDuration(2.5).sec == 2);
  CHECK(rosDuration(2.5).nanosec == 500000000u);
  CHECK(rosDuration(1.9999999999).sec == 2);  // rounds up into the next second, never nanosec = 1e9
  CHECK(rosDuration(1.9999999999).nanosec == 0u);
  CHECK(rosDuration(3.0000000004).nanosec == 0u);
  CHECK(rosDuration(3.0000000006).nanosec == 1u);
}

TEST_CASE("duet plan of configurations in different components says no motion exists, at once, and exits 1") {
  // The first UR5 query of the committed set whose start and goal readings lie in opposite lift classes.
  std::ifstream in(test::robotsPath("queries/platforms.json"));
  const nlohmann::json set = nlohmann::json::parse(in);
  const std::string dir = tempDir("disconnected");
  std::string file;
  for (const nlohmann::json& cell : set.at("cells")) {
    if (cell.at("platform") != "ur5" || !file.empty()) continue;
    for (const nlohmann::json& q : cell.at("queries")) {
      nlohmann::json j = {{"setup", cell.at("setup")}, {"scene", cell.at("scene")}, {"constraint", cell.at("constraint")},
                          {"start", {{"left", q.at("start").at("left")}, {"right", q.at("start").at("right")}}},
                          {"goal", {{"left", q.at("goal").at("left")}, {"right", q.at("goal").at("right")}}},
                          {"options", {{"time_limit", 60}}}};
      const std::string f = writeQuery(dir, "q.json", j);
      auto parsed = parseQuery(f, robotsDir());
      REQUIRE(parsed.ok());
      auto p = makeProblem(parsed.value());
      REQUIRE(p.ok());
      const BimanualSystem& sys = *p.value().system;
      const LiftClass lift(sys);
      const EndpointSpec& s = parsed.value().start;
      const EndpointSpec& g = parsed.value().goal;
      if (lift.compare(sys.fromLeftRight(s.left, s.right), sys.fromLeftRight(g.left, g.right)) == -1) {
        file = f;
        break;
      }
    }
  }
  REQUIRE(!file.empty());
  std::ostringstream out, err;
  // A 60 s limit: only the proof answers at once (a search would run to the limit).
  REQUIRE(runPlan(file, PlanOptions{dir, false, "", true}, robotsDir(), out, err) == kExitFailure);
  INFO(out.str() << err.str());
  CHECK_THAT(err.str(), Catch::Contains("no motion exists"));
  CHECK_THAT(err.str(), Catch::Contains("connected component"));
  CHECK_THAT(out.str(), Catch::Contains("start and goal disconnected"));
}

TEST_CASE("duet plan's defaults give the iiwa shelves queries the path quality of the benchmark's settings", "[quality]") {
  // The committed queries as a user runs them (no options but the seed) against `duet bench iiwa-shelves`'s
  // settings (route search, Cohn et al.'s 8-D cost) over three seeds: the default is within 10 % of their
  // median C-space length (it minimises that length itself, so it is usually shorter).
  for (const char* name : {"iiwa_top_middle", "iiwa_middle_bottom", "iiwa_bottom_top"}) {
    INFO(name);
    auto q = parseQuery(test::robotsPath(std::string("queries/") + name + ".json"), robotsDir());
    REQUIRE(q.ok());
    auto p = makeProblem(q.value());
    REQUIRE(p.ok());
    const Problem& problem = p.value();
    const auto run = [&](const Query& query) {
      PipelineSettings s = makeSettings(query);
      s.shortcut_time_limit = s.repair_time_limit = s.route.time_limit = 1e6;  // work budgets only (sanitizer builds)
      Pipeline pipe(problem, s);
      const PipelineResult r = pipe.run(makeEndpoint(query.start), makeEndpoint(query.goal));
      INFO(to_string(r.status) << " " << r.message);
      REQUIRE(r.status == PipelineStatus::kVerified);
      return r.length;
    };
    REQUIRE(q.value().route_search);  // the default
    const double by_default = run(q.value());
    std::vector<double> bench;
    for (std::uint64_t seed = 1; seed <= 3; ++seed) {
      Query b = q.value();
      b.seed = seed;
      b.route_search = true;
      b.cost = PathCost::kArmAngle;
      bench.push_back(run(b));
    }
    std::sort(bench.begin(), bench.end());
    CHECK(by_default <= 1.1 * bench[1]);
  }
}

TEST_CASE("duet plan at a 100 Hz control rate exports 100 Hz samples that were verified at 1 kHz, and says so") {
  const std::string dir = tempDir("rate100");
  std::ifstream in(test::robotsPath("queries/demo_tray.json"));
  nlohmann::json query = nlohmann::json::parse(in);
  query["setup"] = test::robotsPath("setups/dual_gen3.json");
  query["scene"] = test::robotsPath("scenes/gen3_sparse.json");
  query["options"]["control_rate"] = 100;
  const std::string file = dir + "/query.json";
  {
    std::ofstream q(file);
    q << query.dump(1);
  }
  PlanOptions opt{dir, false, "", true};
  std::ostringstream out, err;
  const int code = runPlan(file, opt, robotsDir(), out, err);
  INFO(out.str() << err.str());
  REQUIRE(code == kExitOk);
  CHECK_THAT(out.str(), Catch::Contains("verified at 1000 Hz"));
  std::ifstream jin(dir + "/trajectory.json");
  const nlohmann::json j = nlohmann::json::parse(jin);
  CHECK(j.at("verify_rate_hz").get<double>() == 1000.0);
  const auto& time = j.at("time");
  REQUIRE(time.size() > 3);
  CHECK(time[1].get<double>() == Approx(0.01).margin(1e-12));
  CHECK(j.at("status") == "verified");
}
