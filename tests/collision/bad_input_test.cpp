// Bad external data: every error names the file, the field and the value.
#include <filesystem>
#include <fstream>
#include <unistd.h>

#include "collision_test_util.hpp"
#include "duet/collision/mesh.hpp"

using namespace duet;

namespace {

// A scratch directory unique to this test run.
std::filesystem::path scratchDir() {
  static const std::filesystem::path dir = [] {
    auto d = std::filesystem::temp_directory_path() / ("duet_collision_test_" + std::to_string(::getpid()));
    std::filesystem::create_directories(d);
    return d;
  }();
  return dir;
}

std::string writeFile(const std::string& name, const std::string& text) {
  const auto path = scratchDir() / name;
  std::ofstream(path) << text;
  return path.string();
}

std::string sceneWith(const std::string& obstacle) {
  return R"({"name": "t", "obstacles": [{"name": "table", "type": "box", "size": [1, 1, 0.1]}, )" + obstacle + "]}";
}

}  // namespace

TEST_CASE("scene errors name the file, the field and the value", "[collision][bad_input]") {
  struct Bad {
    const char* what;
    std::string obstacle;
    std::string field;
    std::string value;
  };
  const Bad cases[] = {
      {"negative radius", R"({"name": "s", "type": "sphere", "radius": -0.1})", "obstacles[1].radius", "-0.1"},
      {"NaN pose (null)", R"({"name": "s", "type": "sphere", "radius": 0.1, "pose": {"xyz": [0, null, 0]}})",
       "obstacles[1].pose.xyz[1]", "null"},
      {"unknown type", R"({"name": "s", "type": "cone", "radius": 0.1})", "obstacles[1].type", "cone"},
      {"missing mesh file", R"({"name": "m", "type": "mesh", "file": "no_such_mesh.obj"})", "obstacles[1].file",
       (scratchDir() / "no_such_mesh.obj").string()},
      {"zero box size", R"({"name": "b", "type": "box", "size": [0.1, 0, 0.1]})", "obstacles[1].size", "[0.1,0,0.1]"},
      {"duplicate name", R"({"name": "table", "type": "sphere", "radius": 0.1})", "obstacles[1].name", "table"},
  };
  int k = 0;
  for (const Bad& b : cases) {
    INFO(b.what);
    const std::string path = writeFile("scene_" + std::to_string(k++) + ".json", sceneWith(b.obstacle));
    auto s = loadScene(path);
    REQUIRE_FALSE(s.ok());
    INFO(s.error().describe());
    CHECK(s.error().file == path);
    CHECK(s.error().field == b.field);
    CHECK(s.error().value == b.value);
  }
  auto missing = loadScene((scratchDir() / "absent.json").string());
  REQUIRE_FALSE(missing.ok());
  CHECK(missing.error().file == (scratchDir() / "absent.json").string());
}

TEST_CASE("a scene mesh obstacle loads as its convex hull", "[collision]") {
  // A unit cube as OBJ with one interior vertex (which the hull drops) and quad faces (fanned).
  const std::string obj = writeFile("cube.obj",
                                    "# cube\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\nv 1 0 1\nv 1 1 1\nv 0 1 1\n"
                                    "v 0.5 0.5 0.5\nf 1 2 3 4\nf 5/1 6/1 7/1 8/1\nf 1//1 2//1 6//1 5//1\n");
  const std::string path = writeFile("mesh_scene.json", R"({"name": "m", "obstacles": [{"name": "cube", "type": "mesh",
      "file": "cube.obj", "scale": [0.2, 0.2, 0.2], "pose": {"xyz": [0.5, 0, 0.3]}}]})");
  auto s = loadScene(path);
  REQUIRE(s.ok());
  auto mesh = loadMesh(obj, Eigen::Vector3d::Constant(0.2));
  REQUIRE(mesh.ok());
  CHECK(mesh.value().vertices.size() == 9);
  CHECK(mesh.value().triangles.size() == 6);
  auto hull = convexHull(mesh.value().vertices, obj);
  REQUIRE(hull.ok());
  CHECK(hull.value().vertices.size() == 8);
  CHECK(hull.value().triangles.size() == 12);
  // Every hull triangle faces outward: all vertices lie on or behind its plane.
  for (const auto& t : hull.value().triangles) {
    const auto& v = hull.value().vertices;
    const Eigen::Vector3d n = (v[t[1]] - v[t[0]]).cross(v[t[2]] - v[t[0]]);
    for (const auto& p : v) CHECK((p - v[t[0]]).dot(n) <= 1e-12);
  }
  // The mesh obstacle becomes a hull body of the world.
  auto setup = loadBimanualSetup(duet::test::robotsPath("setups/dual_ur5.json"));
  REQUIRE(setup.ok());
  BimanualSetup su = std::move(setup).value();
  su.allowed_collisions.clear();  // the setup's pairs name scene/table, absent here
  CollisionWorldOptions no_ordering;
  no_ordering.ordering_samples = 0;
  auto w = CollisionWorld::create(su, s.value(), no_ordering);
  REQUIRE(w.ok());
  CHECK(w.value().bodyIndex("scene/cube") >= 0);
  CHECK(w.value().shapes().back().kind == CollisionShape::Kind::kHull);
  CHECK(w.value().shapes().back().hull_count == 8);
}

TEST_CASE("OBJ and hull errors name the file, the line and the value", "[collision][bad_input]") {
  const std::string bad_vertex = writeFile("bad_vertex.obj", "v 0 0 0\nv 1 x 0\n");
  auto a = loadObjMesh(bad_vertex);
  REQUIRE_FALSE(a.ok());
  CHECK(a.error().file == bad_vertex);
  CHECK(a.error().field == "line 2");
  CHECK(a.error().value == "v 1 x 0");
  const std::string bad_face = writeFile("bad_face.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 7\n");
  auto b = loadObjMesh(bad_face);
  REQUIRE_FALSE(b.ok());
  CHECK(b.error().field == "line 4");
  CHECK(b.error().value == "7");
  const std::string flat = writeFile("flat.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 3\n");
  auto m = loadObjMesh(flat);
  REQUIRE(m.ok());
  auto h = convexHull(m.value().vertices, flat);
  REQUIRE_FALSE(h.ok());
  CHECK(h.error().file == flat);
  auto stl = loadMesh(writeFile("part.stl", "solid x\nendsolid x\n"));
  REQUIRE_FALSE(stl.ok());
  CHECK(stl.error().value == "stl");
}

TEST_CASE("unknown names in the allowed-collision matrix are errors naming the field and the value",
          "[collision][bad_input]") {
  auto setup = loadBimanualSetup(duet::test::robotsPath("setups/dual_iiwa14_shelves.json"));
  auto scene = loadScene(duet::test::robotsPath("scenes/iiwa_shelves.json"));
  REQUIRE(setup.ok());
  REQUIRE(scene.ok());
  const std::size_t n = setup.value().allowed_collisions.size();
  const std::pair<std::string, std::string> bad[] = {{"left/no_such_link", "object"},
                                                     {"right/gripper", "scene/no_such_obstacle"},
                                                     {"middle/iiwa_link_1", "left/gripper"}};
  for (const auto& [first, second] : bad) {
    BimanualSetup s = setup.value();
    s.allowed_collisions.emplace_back(first, second);
    auto w = CollisionWorld::create(s, scene.value());
    REQUIRE_FALSE(w.ok());
    INFO(w.error().describe());
    CHECK(w.error().file == s.file);
    const bool first_bad = first != "right/gripper";
    CHECK(w.error().field == "allowed_collisions[" + std::to_string(n) + "][" + (first_bad ? "0" : "1") + "]");
    CHECK(w.error().value == (first_bad ? first : second));
  }
  // An unknown held-object transform is an error too.
  CollisionWorldOptions o;
  o.held_transform = "T9";
  auto w = CollisionWorld::create(setup.value(), scene.value(), o);
  REQUIRE_FALSE(w.ok());
  CHECK(w.error().value == "T9");
  CHECK_THROWS_AS(CollisionWorld::create(setup.value(), scene.value(), [] {
                    CollisionWorldOptions p;
                    p.padding = -0.01;
                    return p;
                  }()),
                  std::invalid_argument);
}

TEST_CASE("a missing mesh file of a robot shape is an error naming the mesh file", "[collision][bad_input]") {
  auto setup = loadBimanualSetup(duet::test::robotsPath("setups/dual_gen3.json"));
  auto scene = loadScene(duet::test::robotsPath("scenes/gen3_none.json"));
  REQUIRE(setup.ok());
  REQUIRE(scene.ok());
  BimanualSetup s = setup.value();
  PlacedShape ps;
  ps.name = "camera";
  ps.shape.type = Shape::Type::kMesh;
  ps.shape.mesh_file = (scratchDir() / "camera_missing.obj").string();
  s.arms[1].gripper.push_back(ps);
  auto w = CollisionWorld::create(s, scene.value());
  REQUIRE_FALSE(w.ok());
  CHECK(w.error().file == ps.shape.mesh_file);
}
