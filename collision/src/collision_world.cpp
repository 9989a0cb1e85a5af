#include "duet/collision/collision_world.hpp"

#include <algorithm>
#include <bit>
#include <limits>
#include <optional>
#include <cassert>
#include <cmath>
#include <map>
#include <random>
#include <stdexcept>

#include "duet/collision/mesh.hpp"
#include "narrowphase.hpp"

namespace duet {

const char* to_string(PairClass c) {
  switch (c) {
    case PairClass::kScene: return "scene";
    case PairClass::kArmArm: return "arm-arm";
    case PairClass::kObject: return "object";
    case PairClass::kSelf: return "self";
  }
  return "?";
}

const char* to_string(BodyKind k) {
  switch (k) {
    case BodyKind::kLink: return "link";
    case BodyKind::kGripper: return "gripper";
    case BodyKind::kObject: return "object";
    case BodyKind::kObstacle: return "obstacle";
  }
  return "?";
}

namespace {

constexpr const char* kArmPrefix[2] = {"left/", "right/"};

// Order of pair classes before the empirical ordering (and for pairs that never collided in the samples).
int classRank(PairClass c) {
  switch (c) {
    case PairClass::kScene: return 0;
    case PairClass::kArmArm: return 1;
    case PairClass::kObject: return 2;
    case PairClass::kSelf: return 3;
  }
  return 4;
}

// Counting policies of the isValid traversal: NoCount compiles to nothing (the hot path), Counting fills a
// CheckCounts (isValidCounted). Both run the same code, so the counted run does what isValid does.
struct NoCount {
  void bodyPretest() {}
  void bodyPassed() {}
  void shapePretest() {}
  void narrow(bool /*gjk*/) {}
  void bvhNode() {}
  void posed() {}
};
struct Counting {
  CheckCounts& c;
  void bodyPretest() { ++c.body_pretests; }
  void bodyPassed() { ++c.body_passed; }
  void shapePretest() { ++c.shape_pretests; }
  void narrow(bool gjk) {
    ++c.narrow_tests;
    c.gjk_tests += gjk ? 1 : 0;
  }
  void bvhNode() { ++c.bvh_nodes; }
  void posed() { ++c.bodies_posed; }
};

// Slack of the broad phase's boxes (m, plus this much per m of coordinate): far above the rounding of the
// exact pre-tests (~1e-16 relative), so a pair the hierarchy drops is one whose exact pre-test fails too.
constexpr double kBroadSlack = 1e-9;

}  // namespace

CollisionContext::CollisionContext(const CollisionWorld& world) : world_(&world) {
  for (int a = 0; a < 2; ++a)
    X_BL_[a].assign(static_cast<std::size_t>(world.setup_->arms[a].model->numLinks()), Eigen::Isometry3d::Identity());
  poses_.resize(world.shapes_.size());
  for (std::size_t i = 0; i < world.shapes_.size(); ++i) {
    const CollisionShape& s = world.shapes_[i];
    ShapePose& P = poses_[i];
    P.R = s.X_PS.linear();
    P.p = s.X_PS.translation();
    P.c = P.R * s.bound_center + P.p;
  }
  body_c_.resize(world.bodies_.size());
  for (std::size_t i = 0; i < world.bodies_.size(); ++i) body_c_[i] = world.bodies_[i].bound_center;
  posed_.assign(world.bodies_.size(), 0);
}

int CollisionWorld::bodyIndex(const std::string& name) const {
  for (std::size_t i = 0; i < bodies_.size(); ++i)
    if (bodies_[i].name == name) return static_cast<int>(i);
  return -1;
}

Expected<CollisionWorld> CollisionWorld::create(const BimanualSetup& setup, const Scene& scene,
                                                const CollisionWorldOptions& options) {
  if (!std::isfinite(options.padding) || options.padding < 0.0)
    throw std::invalid_argument("CollisionWorldOptions::padding must be finite and >= 0, got " +
                                std::to_string(options.padding));
  for (int a = 0; a < 2; ++a)
    if (!setup.arms[a].model) throw std::invalid_argument("CollisionWorld::create: setup arm without a model");
  CollisionWorld w;
  w.setup_ = std::make_shared<const BimanualSetup>(setup);
  w.padding_ = options.padding;

  // Meshes are shared between the two arms (same URDF): hull each file once.
  std::map<std::pair<std::string, std::array<double, 3>>, std::pair<int, int>> hull_cache;  // -> (vbegin, tbegin)
  std::map<std::pair<std::string, std::array<double, 3>>, std::pair<int, int>> hull_counts;

  std::optional<LoadError> error;
  auto addShape = [&](const PlacedShape& ps, int body, int arm, int link, const Eigen::Isometry3d& X_PS) -> bool {
    CollisionShape s;
    s.body = body;
    s.name = ps.name;
    s.arm = arm;
    s.link = link;
    s.X_PS = X_PS;
    switch (ps.shape.type) {
      case Shape::Type::kBox:
        s.kind = CollisionShape::Kind::kBox;
        s.half_extents = 0.5 * ps.shape.box_size;
        s.box_half = s.half_extents;
        s.bound_radius = s.half_extents.norm();
        break;
      case Shape::Type::kSphere:
        s.kind = CollisionShape::Kind::kSphere;
        s.radius = ps.shape.radius;
        s.box_half = Eigen::Vector3d::Constant(s.radius);
        s.bound_radius = s.radius;
        break;
      case Shape::Type::kCylinder:
        s.kind = CollisionShape::Kind::kCylinder;
        s.radius = ps.shape.radius;
        s.half_length = 0.5 * ps.shape.length;
        s.box_half = Eigen::Vector3d(s.radius, s.radius, s.half_length);
        s.bound_radius = std::hypot(s.radius, s.half_length);
        break;
      case Shape::Type::kMesh: {
        s.kind = CollisionShape::Kind::kHull;
        const auto key = std::make_pair(ps.shape.mesh_file, std::array<double, 3>{ps.shape.mesh_scale.x(),
                                                                                 ps.shape.mesh_scale.y(),
                                                                                 ps.shape.mesh_scale.z()});
        auto it = hull_cache.find(key);
        if (it == hull_cache.end()) {
          auto mesh = loadMesh(ps.shape.mesh_file, ps.shape.mesh_scale);
          if (!mesh.ok()) {
            error = mesh.error();
            return false;
          }
          auto hull = convexHull(mesh.value().vertices, ps.shape.mesh_file);
          if (!hull.ok()) {
            error = hull.error();
            return false;
          }
          const int vb = static_cast<int>(w.hull_vertices_.size());
          const int tb = static_cast<int>(w.hull_triangles_.size());
          w.hull_vertices_.insert(w.hull_vertices_.end(), hull.value().vertices.begin(), hull.value().vertices.end());
          w.hull_triangles_.insert(w.hull_triangles_.end(), hull.value().triangles.begin(), hull.value().triangles.end());
          it = hull_cache.emplace(key, std::make_pair(vb, tb)).first;
          hull_counts[key] = {static_cast<int>(hull.value().vertices.size()), static_cast<int>(hull.value().triangles.size())};
        }
        s.hull_begin = it->second.first;
        s.tri_begin = it->second.second;
        s.hull_count = hull_counts[key].first;
        s.tri_count = hull_counts[key].second;
        Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
        Eigen::Vector3d hi = -lo;
        for (int i = 0; i < s.hull_count; ++i) {
          lo = lo.cwiseMin(w.hull_vertices_[static_cast<std::size_t>(s.hull_begin + i)]);
          hi = hi.cwiseMax(w.hull_vertices_[static_cast<std::size_t>(s.hull_begin + i)]);
        }
        s.box_center = 0.5 * (lo + hi);
        s.box_half = 0.5 * (hi - lo);
        s.bound_center = s.box_center;
        for (int i = 0; i < s.hull_count; ++i)
          s.bound_radius = std::max(s.bound_radius,
                                    (w.hull_vertices_[static_cast<std::size_t>(s.hull_begin + i)] - s.bound_center).norm());
        break;
      }
    }
    w.shapes_.push_back(std::move(s));
    return true;
  };
  auto addBody = [&](std::string name, BodyKind kind, int arm, int link, int joint) {
    w.bodies_.push_back(CollisionBody{std::move(name), kind, arm, link, joint});
    return static_cast<int>(w.bodies_.size()) - 1;
  };

  // Moving bodies, arm by arm: links, gripper, then (left arm only) the held object.
  int object_body = -1;
  int gripper_body[2] = {-1, -1};
  const NamedTransform* held = nullptr;
  if (!options.held_transform.empty()) {
    held = setup.transform(options.held_transform);
    if (held == nullptr)
      return LoadError{setup.file, "transforms", options.held_transform, "unknown transform name for the held object"};
  }
  for (int a = 0; a < 2; ++a) {
    const ArmSetup& arm = setup.arms[a];
    const RobotModel& model = *arm.model;
    for (int l = 0; l < model.numLinks(); ++l) {
      const LinkInfo& L = model.links()[static_cast<std::size_t>(l)];
      if (L.collision.empty()) continue;
      const int b = addBody(kArmPrefix[a] + L.name, BodyKind::kLink, a, l, L.joint);
      for (const PlacedShape& ps : L.collision)
        if (!addShape(ps, b, a, l, ps.X_PS)) return *error;
    }
    const int ee_joint = model.links()[static_cast<std::size_t>(arm.ee_link)].joint;
    if (!arm.gripper.empty()) {
      gripper_body[a] = addBody(std::string(kArmPrefix[a]) + "gripper", BodyKind::kGripper, a, arm.ee_link, ee_joint);
      for (const PlacedShape& ps : arm.gripper)
        if (!addShape(ps, gripper_body[a], a, arm.ee_link, ps.X_PS)) return *error;
    }
    if (a == 0 && held != nullptr && !held->held_object.empty()) {
      object_body = addBody("object", BodyKind::kObject, 0, arm.ee_link, ee_joint);
      for (const PlacedShape& ps : held->held_object)
        if (!addShape(ps, object_body, 0, arm.ee_link, arm.X_EeT * ps.X_PS)) return *error;
    }
  }
  w.num_static_begin_ = static_cast<int>(w.shapes_.size());
  for (const PlacedShape& ps : scene.obstacles) {
    const int b = addBody("scene/" + ps.name, BodyKind::kObstacle, -1, -1, -1);
    if (!addShape(ps, b, -1, -1, ps.X_PS)) return *error;
  }
  if (w.shapes_.size() > 65535) return LoadError{scene.file, "obstacles", std::to_string(w.shapes_.size()), "too many shapes"};

  for (int a = 0; a < 2; ++a) {
    for (int i = 0; i < w.num_static_begin_; ++i)
      if (w.shapes_[static_cast<std::size_t>(i)].arm == a) w.moving_[a].emplace_back(i, w.shapes_[static_cast<std::size_t>(i)].link);
    std::stable_sort(w.moving_[a].begin(), w.moving_[a].end(), [](auto x, auto y) { return x.second < y.second; });
  }

  // Body bounding spheres (parent frame) enclosing the shapes' bounding spheres.
  for (std::size_t bi = 0; bi < w.bodies_.size(); ++bi) {
    Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
    Eigen::Vector3d hi = -lo;
    for (const CollisionShape& s : w.shapes_) {
      if (s.body != static_cast<int>(bi)) continue;
      const Eigen::Vector3d c = s.X_PS * s.bound_center;
      lo = lo.cwiseMin(c - Eigen::Vector3d::Constant(s.bound_radius));
      hi = hi.cwiseMax(c + Eigen::Vector3d::Constant(s.bound_radius));
    }
    CollisionBody& B = w.bodies_[bi];
    B.bound_center = 0.5 * (lo + hi);
    B.bound_radius = 0.0;
    for (const CollisionShape& s : w.shapes_)
      if (s.body == static_cast<int>(bi))
        B.bound_radius = std::max(B.bound_radius, (s.X_PS * s.bound_center - B.bound_center).norm() + s.bound_radius);
  }

  // Allowed-collision matrix: structural rules, then the setup's pairs.
  const std::size_t nb = w.bodies_.size();
  w.allowed_.assign(nb * nb, 0);
  auto ruleAllows = [&](const CollisionBody& x, const CollisionBody& y) {
    if (x.kind == BodyKind::kObstacle && y.kind == BodyKind::kObstacle) return true;
    if (x.kind == BodyKind::kObstacle || y.kind == BodyKind::kObstacle) {
      const CollisionBody& other = x.kind == BodyKind::kObstacle ? y : x;
      return other.kind == BodyKind::kLink && other.joint == -1;  // base links are welded to the world
    }
    if (x.kind == BodyKind::kObject || y.kind == BodyKind::kObject) {
      const CollisionBody& other = x.kind == BodyKind::kObject ? y : x;
      if (other.kind == BodyKind::kGripper) return true;
      const int ee_joint = setup.arms[other.arm].model->links()[static_cast<std::size_t>(setup.arms[other.arm].ee_link)].joint;
      return other.joint == ee_joint;  // the ee links (and what is welded to them) hold the object
    }
    if (x.arm == y.arm) return std::abs(x.joint - y.joint) <= 1;  // welded or joint-adjacent
    return false;
  };
  for (std::size_t i = 0; i < nb; ++i)
    for (std::size_t j = 0; j < nb; ++j)
      w.allowed_[i * nb + j] = (i == j || ruleAllows(w.bodies_[i], w.bodies_[j])) ? 1 : 0;

  // Resolves one allowed_collisions name to a body index (-1: a valid name without geometry here).
  auto resolve = [&](const std::string& name, const std::string& field, int& body) -> std::optional<LoadError> {
    body = -1;
    if (name == "object") {
      body = object_body;
      return std::nullopt;
    }
    for (int a = 0; a < 2; ++a) {
      const std::string prefix = kArmPrefix[a];
      if (name.rfind(prefix, 0) == 0) {
        const std::string rest = name.substr(prefix.size());
        if (rest == "gripper") {
          body = gripper_body[a];
          return std::nullopt;
        }
        if (setup.arms[a].model->linkIndex(rest) < 0)
          return LoadError{setup.file, field, name, "unknown link of the " + std::string(a == 0 ? "left" : "right") + " arm"};
        body = w.bodyIndex(name);
        return std::nullopt;
      }
    }
    if (name.rfind("scene/", 0) == 0) {
      body = w.bodyIndex(name);
      if (body < 0) return LoadError{setup.file, field, name, "no obstacle of that name in scene '" + scene.name + "'"};
      return std::nullopt;
    }
    return LoadError{setup.file, field, name,
                     "unknown collision body (expected left/<link>, right/<link>, left/gripper, right/gripper, object "
                     "or scene/<obstacle>)"};
  };
  for (std::size_t k = 0; k < setup.allowed_collisions.size(); ++k) {
    int bi = -1;
    int bj = -1;
    const std::string f = "allowed_collisions[" + std::to_string(k) + "]";
    if (auto e = resolve(setup.allowed_collisions[k].first, f + "[0]", bi)) return *e;
    if (auto e = resolve(setup.allowed_collisions[k].second, f + "[1]", bj)) return *e;
    if (bi < 0 || bj < 0) continue;
    w.allowed_[static_cast<std::size_t>(bi) * nb + static_cast<std::size_t>(bj)] = 1;
    w.allowed_[static_cast<std::size_t>(bj) * nb + static_cast<std::size_t>(bi)] = 1;
  }

  // Flat candidate shape pairs.
  std::vector<std::vector<int>> shapes_of(nb);
  for (std::size_t i = 0; i < w.shapes_.size(); ++i) shapes_of[static_cast<std::size_t>(w.shapes_[i].body)].push_back(static_cast<int>(i));
  using K = CollisionShape::Kind;
  for (std::size_t bi = 0; bi < nb; ++bi) {
    for (std::size_t bj = bi + 1; bj < nb; ++bj) {
      if (w.allowed_[bi * nb + bj]) continue;
      const CollisionBody& x = w.bodies_[bi];
      const CollisionBody& y = w.bodies_[bj];
      PairClass cls = PairClass::kSelf;
      if (x.kind == BodyKind::kObstacle || y.kind == BodyKind::kObstacle) cls = PairClass::kScene;
      else if (x.kind == BodyKind::kObject || y.kind == BodyKind::kObject) cls = PairClass::kObject;
      else if (x.arm != y.arm) cls = PairClass::kArmArm;
      CandidateBodyPair bp;
      bp.a = static_cast<std::uint16_t>(bi);
      bp.b = static_cast<std::uint16_t>(bj);
      if (x.kind == BodyKind::kObstacle) std::swap(bp.a, bp.b);
      bp.cls = cls;
      // Obstacles are pre-tested as boxes (a's sphere vs the obstacle's box), except spheres: sphere vs sphere.
      const auto isSphereObstacle = [&](std::size_t body) {
        return w.bodies_[body].kind == BodyKind::kObstacle && shapes_of[body].size() == 1 &&
               w.shapes_[static_cast<std::size_t>(shapes_of[body][0])].kind == K::kSphere;
      };
      bp.b_static = w.bodies_[bp.b].kind == BodyKind::kObstacle && !isSphereObstacle(bp.b);
      {
        const double ra = w.bodies_[bp.a].bound_radius;
        const double rb = bp.b_static ? 0.0 : w.bodies_[bp.b].bound_radius;
        bp.reach2 = (ra + rb + w.padding_) * (ra + rb + w.padding_);
      }
      bp.begin = static_cast<std::uint32_t>(w.pairs_.size());
      for (int sa : shapes_of[bi]) {
        for (int sb : shapes_of[bj]) {
          CandidatePair p;
          int a = sa;
          int b = sb;
          if (a >= w.num_static_begin_) std::swap(a, b);
          p.a = static_cast<std::uint16_t>(a);
          p.b = static_cast<std::uint16_t>(b);
          p.cls = cls;
          p.b_static = b >= w.num_static_begin_ && w.shapes_[static_cast<std::size_t>(b)].kind != K::kSphere;
          const CollisionShape& A = w.shapes_[static_cast<std::size_t>(a)];
          const CollisionShape& B = w.shapes_[static_cast<std::size_t>(b)];
          const double pad = w.padding_;
          p.reach2 = p.b_static ? (A.bound_radius + pad) * (A.bound_radius + pad)
                                : (A.bound_radius + B.bound_radius + pad) * (A.bound_radius + B.bound_radius + pad);
          auto is = [](const CollisionShape& s, K k) { return s.kind == k; };
          p.narrow = narrow::kGjk;
          if (is(A, K::kSphere) && is(B, K::kSphere)) {
            p.narrow = narrow::kSphereSphere;
          } else if (is(A, K::kSphere) && is(B, K::kBox)) {
            p.narrow = narrow::kSphereBox;
          } else if (is(A, K::kBox) && is(B, K::kSphere)) {
            p.narrow = narrow::kSphereBox;
            p.swapped = true;
          } else if (is(A, K::kSphere) && is(B, K::kCylinder)) {
            p.narrow = narrow::kSphereCylinder;
          } else if (is(A, K::kCylinder) && is(B, K::kSphere)) {
            p.narrow = narrow::kSphereCylinder;
            p.swapped = true;
          }
          w.pairs_.push_back(p);
        }
      }
      bp.end = static_cast<std::uint32_t>(w.pairs_.size());
      w.body_pairs_.push_back(bp);
    }
  }
  std::stable_sort(w.body_pairs_.begin(), w.body_pairs_.end(), [](const CandidateBodyPair& p, const CandidateBodyPair& q) {
    return classRank(p.cls) < classRank(q.cls);
  });
  std::vector<std::vector<std::uint32_t>> shape_order(w.body_pairs_.size());
  for (std::size_t k = 0; k < w.body_pairs_.size(); ++k)
    for (std::uint32_t i = w.body_pairs_[k].begin; i < w.body_pairs_[k].end; ++i) shape_order[k].push_back(i);
  w.rebuildPairs(shape_order);
  w.layoutBodies();
  if (options.ordering_samples > 0) w.orderPairs(options);
  w.buildBroadPhase(options.ordering_samples);
  return w;
}

void CollisionWorld::rebuildPairs(const std::vector<std::vector<std::uint32_t>>& shape_order) {
  // Lays the shape pairs out contiguously in body-pair order (shape_order[k] lists body pair k's shape pairs).
  std::vector<CandidatePair> pairs;
  pairs.reserve(pairs_.size());
  for (std::size_t k = 0; k < body_pairs_.size(); ++k) {
    body_pairs_[k].begin = static_cast<std::uint32_t>(pairs.size());
    for (std::uint32_t i : shape_order[k]) pairs.push_back(pairs_[i]);
    body_pairs_[k].end = static_cast<std::uint32_t>(pairs.size());
  }
  pairs_ = std::move(pairs);
}

void CollisionWorld::orderPairs(const CollisionWorldOptions& options) {
  // Greedy set cover over seeded random states: repeatedly take the body pair that collides in the most states
  // not yet covered by the body pairs before it, so that isValid on a colliding state exits after few pairs.
  // Body pairs that never add coverage keep the static class order after the covering ones. Within a body
  // pair, shape pairs are sorted by how often they collide.
  const int ns = options.ordering_samples;
  const std::size_t words = (static_cast<std::size_t>(ns) + 63) / 64;
  const std::size_t nbp = body_pairs_.size();
  std::vector<std::uint64_t> hits(nbp * words, 0);
  std::vector<int> shape_hits(pairs_.size(), 0);
  std::mt19937_64 rng(options.ordering_seed);
  CollisionContext ctx(*this);
  VectorX q[2];
  for (int s = 0; s < ns; ++s) {
    for (int a = 0; a < 2; ++a) {
      const RobotModel& m = *setup_->arms[a].model;
      q[a].resize(m.dof());
      for (int j = 0; j < m.dof(); ++j) {
        std::uniform_real_distribution<double> u(m.samplingLower()[j], m.samplingUpper()[j]);
        q[a][j] = u(rng);
      }
    }
    updatePoses(q[0], q[1], ctx);
    for (std::size_t k = 0; k < nbp; ++k) {
      bool any = false;
      for (std::uint32_t i = body_pairs_[k].begin; i < body_pairs_[k].end; ++i) {
        if (pairCollides(pairs_[i], ctx)) {
          ++shape_hits[i];
          any = true;
        }
      }
      if (any) hits[k * words + static_cast<std::size_t>(s) / 64] |= std::uint64_t{1} << (s % 64);
    }
  }
  std::vector<std::uint64_t> covered(words, 0);
  std::vector<bool> taken(nbp, false);
  std::vector<std::size_t> order;
  std::vector<int> gains;
  order.reserve(nbp);
  for (;;) {
    std::size_t best = nbp;
    int best_gain = 0;
    for (std::size_t k = 0; k < nbp; ++k) {
      if (taken[k]) continue;
      int gain = 0;
      for (std::size_t wd = 0; wd < words; ++wd) gain += std::popcount(hits[k * words + wd] & ~covered[wd]);
      if (gain > best_gain) {
        best_gain = gain;
        best = k;
      }
    }
    if (best == nbp) break;
    taken[best] = true;
    order.push_back(best);
    gains.push_back(best_gain);
    for (std::size_t wd = 0; wd < words; ++wd) covered[wd] |= hits[best * words + wd];
  }
  for (std::size_t k = 0; k < nbp; ++k)
    if (!taken[k]) order.push_back(k);
  std::vector<CandidateBodyPair> body_pairs;
  std::vector<std::vector<std::uint32_t>> shape_order;
  for (std::size_t k : order) {
    body_pairs.push_back(body_pairs_[k]);
    std::vector<std::uint32_t> idx;
    for (std::uint32_t i = body_pairs_[k].begin; i < body_pairs_[k].end; ++i) idx.push_back(i);
    std::stable_sort(idx.begin(), idx.end(), [&](std::uint32_t x, std::uint32_t y) { return shape_hits[x] > shape_hits[y]; });
    shape_order.push_back(std::move(idx));
  }
  body_pairs_ = std::move(body_pairs);
  rebuildPairs(shape_order);
  gains.resize(nbp, 0);
  greedy_gain_ = std::move(gains);
}

void CollisionWorld::linkPoses(const Eigen::Ref<const VectorX>& q_left, const Eigen::Ref<const VectorX>& q_right,
                               CollisionContext& ctx) const {
  assert(ctx.world_ == this && "CollisionContext made from another world");
  for (int a = 0; a < 2; ++a) {
    const ArmSetup& arm = setup_->arms[a];
    const auto& q = a == 0 ? q_left : q_right;
    assert(q.size() == arm.model->dof());
    arm.model->forwardKinematicsAll(q, ctx.X_BL_[a].data());
  }
  for (std::size_t bi = 0; bi < first_obstacle_body_; ++bi) {
    const CollisionBody& B = bodies_[bi];
    const ArmSetup& arm = setup_->arms[B.arm];
    const Eigen::Isometry3d& X_BL = ctx.X_BL_[B.arm][static_cast<std::size_t>(B.link)];
    ctx.body_c_[bi] = arm.X_WB * (X_BL * B.bound_center);
  }
}

void CollisionWorld::poseBody(std::size_t body, CollisionContext& ctx) const {
  // The world pose of each shape of a moving body: X_WS = X_WB * X_BL * X_LS (the same expressions for every
  // caller, so lazy and eager poses are the same bits).
  const CollisionBody& B = bodies_[body];
  const ArmSetup& arm = setup_->arms[B.arm];
  const Eigen::Isometry3d& X_BL = ctx.X_BL_[B.arm][static_cast<std::size_t>(B.link)];
  Eigen::Matrix3d R_WL;
  Eigen::Vector3d p_WL;
  R_WL.noalias() = arm.X_WB.linear() * X_BL.linear();
  p_WL.noalias() = arm.X_WB.linear() * X_BL.translation();
  p_WL += arm.X_WB.translation();
  for (std::uint32_t si = body_shapes_[body]; si < body_shapes_[body + 1]; ++si) {
    const CollisionShape& s = shapes_[si];
    CollisionContext::ShapePose& P = ctx.poses_[si];
    P.R.noalias() = R_WL * s.X_PS.linear();
    P.p.noalias() = R_WL * s.X_PS.translation();
    P.p += p_WL;
    P.c.noalias() = P.R * s.bound_center;
    P.c += P.p;
  }
}

void CollisionWorld::layoutBodies() {
  const std::size_t nb = bodies_.size();
  first_obstacle_body_ = static_cast<std::uint32_t>(nb);
  for (std::size_t i = 0; i < nb; ++i)
    if (bodies_[i].kind == BodyKind::kObstacle) {
      first_obstacle_body_ = static_cast<std::uint32_t>(i);
      break;
    }
  num_obstacles_ = static_cast<std::uint32_t>(nb) - first_obstacle_body_;
  body_shapes_.assign(nb + 1, 0);
  std::uint32_t si = 0;
  for (std::size_t b = 0; b < nb; ++b) {
    const bool moving = b < first_obstacle_body_;
    if (moving != (bodies_[b].arm >= 0)) throw std::logic_error("CollisionWorld: moving bodies must precede obstacles");
    body_shapes_[b] = si;
    while (si < shapes_.size() && shapes_[si].body == static_cast<int>(b)) ++si;
  }
  body_shapes_[nb] = si;
  if (si != shapes_.size()) throw std::logic_error("CollisionWorld: shapes must be stored body by body");
  double scale = 1.0;
  for (int a = 0; a < 2; ++a) scale = std::max(scale, setup_->arms[a].X_WB.translation().cwiseAbs().maxCoeff() + 1.0);
  for (std::size_t b = first_obstacle_body_; b < nb; ++b)
    scale = std::max(scale, bodies_[b].bound_center.cwiseAbs().maxCoeff() + bodies_[b].bound_radius);
  slack_ = kBroadSlack * (1.0 + scale);
}

void CollisionWorld::buildBroadPhase(int ordering_samples) {
  // The prefix: the leading pairs of the greedy cover that each catch at least kPrefixShare of the samples.
  constexpr double kPrefixShare = 0.005;
  constexpr std::uint32_t kMaxPrefix = 48;
  const int min_gain = std::max(1, static_cast<int>(std::ceil(kPrefixShare * std::max(ordering_samples, 0))));
  prefix_ = 0;
  while (prefix_ < greedy_gain_.size() && prefix_ < kMaxPrefix && greedy_gain_[prefix_] >= min_gain) ++prefix_;

  struct Item {
    Eigen::Vector3d lo, hi;
    std::int32_t slot;
  };
  std::vector<Item> items;
  for (std::uint32_t j = 0; j < num_obstacles_; ++j) {
    const std::size_t b = first_obstacle_body_ + j;
    const CollisionShape& s = shapes_[body_shapes_[b]];
    Item it;
    it.slot = static_cast<std::int32_t>(j);
    if (s.kind == CollisionShape::Kind::kSphere) {  // sphere vs sphere pre-test: the obstacle body's sphere
      it.lo = bodies_[b].bound_center - Eigen::Vector3d::Constant(bodies_[b].bound_radius);
      it.hi = bodies_[b].bound_center + Eigen::Vector3d::Constant(bodies_[b].bound_radius);
    } else {  // sphere vs the obstacle's box
      const Eigen::Vector3d c = s.X_PS.linear() * s.box_center + s.X_PS.translation();
      const Eigen::Vector3d h = s.X_PS.linear().cwiseAbs() * s.box_half;
      it.lo = c - h;
      it.hi = c + h;
    }
    items.push_back(it);
  }
  const double slack = slack_;
  for (Item& it : items) {
    it.lo.array() -= slack;
    it.hi.array() += slack;
  }

  // Top-down build, surface-area heuristic on the boxes' centres; median splits below depth 32 keep the
  // traversal stack (64) sufficient.
  bvh_.clear();
  auto area = [](const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
    const Eigen::Vector3d e = (hi - lo).cwiseMax(0.0);
    return e.x() * e.y() + e.y() * e.z() + e.z() * e.x();
  };
  auto build = [&](auto&& self, std::size_t begin, std::size_t end, int depth) -> std::int32_t {
    const std::int32_t index = static_cast<std::int32_t>(bvh_.size());
    bvh_.push_back(BvhNode{});
    Eigen::Vector3d lo = items[begin].lo, hi = items[begin].hi;
    for (std::size_t i = begin + 1; i < end; ++i) {
      lo = lo.cwiseMin(items[i].lo);
      hi = hi.cwiseMax(items[i].hi);
    }
    for (int d = 0; d < 3; ++d) {
      bvh_[static_cast<std::size_t>(index)].lo[d] = lo[d];
      bvh_[static_cast<std::size_t>(index)].hi[d] = hi[d];
    }
    if (end - begin == 1) {
      bvh_[static_cast<std::size_t>(index)].left = -1 - items[begin].slot;
      bvh_[static_cast<std::size_t>(index)].right = -1;
      return index;
    }
    const std::size_t n = end - begin;
    auto centre = [](const Item& it, int d) { return it.lo[d] + it.hi[d]; };
    int best_axis = 0;
    std::size_t best_split = begin + n / 2;
    if (depth < 32) {
      double best_cost = std::numeric_limits<double>::infinity();
      std::vector<double> left_area(n);
      for (int d = 0; d < 3; ++d) {
        std::stable_sort(items.begin() + static_cast<std::ptrdiff_t>(begin), items.begin() + static_cast<std::ptrdiff_t>(end),
                         [&](const Item& x, const Item& y) { return centre(x, d) < centre(y, d); });
        Eigen::Vector3d l = items[begin].lo, h = items[begin].hi;
        for (std::size_t i = 1; i < n; ++i) {
          left_area[i] = area(l, h) * static_cast<double>(i);  // boxes [begin, begin + i)
          l = l.cwiseMin(items[begin + i].lo);
          h = h.cwiseMax(items[begin + i].hi);
        }
        l = items[end - 1].lo;
        h = items[end - 1].hi;
        for (std::size_t i = n - 1; i >= 1; --i) {  // right part [begin + i, end)
          const double cost = left_area[i] + area(l, h) * static_cast<double>(n - i);
          if (cost < best_cost) {
            best_cost = cost;
            best_axis = d;
            best_split = begin + i;
          }
          l = l.cwiseMin(items[begin + i - 1].lo);
          h = h.cwiseMax(items[begin + i - 1].hi);
        }
      }
    } else {
      const Eigen::Vector3d e = hi - lo;
      e.maxCoeff(&best_axis);
    }
    std::stable_sort(items.begin() + static_cast<std::ptrdiff_t>(begin), items.begin() + static_cast<std::ptrdiff_t>(end),
                     [&](const Item& x, const Item& y) { return centre(x, best_axis) < centre(y, best_axis); });
    const std::int32_t l = self(self, begin, best_split, depth + 1);
    const std::int32_t r = self(self, best_split, end, depth + 1);
    bvh_[static_cast<std::size_t>(index)].left = l;
    bvh_[static_cast<std::size_t>(index)].right = r;
    return index;
  };
  if (!items.empty()) build(build, 0, items.size(), 0);

  // The rest of the pairs: moving-moving in test order, and the obstacle rows.
  moving_rest_.clear();
  scene_rows_.clear();
  std::vector<std::uint32_t> row_of(first_obstacle_body_, kNoPair);
  for (std::uint32_t k = prefix_; k < body_pairs_.size(); ++k) {
    const CandidateBodyPair& bp = body_pairs_[k];
    if (bp.b < first_obstacle_body_) {
      moving_rest_.push_back(MovingPair{bp.a, bp.b, k, bp.reach2});
      continue;
    }
    if (row_of[bp.a] == kNoPair) {
      row_of[bp.a] = static_cast<std::uint32_t>(scene_rows_.size());
      const double reach = bodies_[bp.a].bound_radius + padding_ + slack;
      scene_rows_.push_back(SceneRow{bp.a, row_of[bp.a], reach * reach});
    }
  }
  std::sort(scene_rows_.begin(), scene_rows_.end(), [](const SceneRow& x, const SceneRow& y) { return x.body < y.body; });
  for (std::uint32_t r = 0; r < scene_rows_.size(); ++r) {
    row_of[scene_rows_[r].body] = r;
    scene_rows_[r].row = r;
  }
  scene_pair_.assign(scene_rows_.size() * num_obstacles_, kNoPair);
  for (std::uint32_t k = prefix_; k < body_pairs_.size(); ++k) {
    const CandidateBodyPair& bp = body_pairs_[k];
    if (bp.b < first_obstacle_body_) continue;
    scene_pair_[static_cast<std::size_t>(row_of[bp.a]) * num_obstacles_ + (bp.b - first_obstacle_body_)] = k;
  }
}

void CollisionWorld::updatePoses(const Eigen::Ref<const VectorX>& q_left, const Eigen::Ref<const VectorX>& q_right,
                                 CollisionContext& ctx) const {
  linkPoses(q_left, q_right, ctx);
  for (std::size_t bi = 0; bi < first_obstacle_body_; ++bi) poseBody(bi, ctx);
  ctx.all_posed_ = true;
}

Eigen::Isometry3d CollisionWorld::shapePose(const CollisionContext& ctx, int i) const {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = ctx.poses_[static_cast<std::size_t>(i)].R;
  X.translation() = ctx.poses_[static_cast<std::size_t>(i)].p;
  return X;
}

template <bool kBoxFilter, class Counter>
bool CollisionWorld::pairWithinT(const CandidatePair& pair, const CollisionContext& ctx, double pad, double reach2,
                                 Counter& count) const {
  count.shapePretest();
  const CollisionContext::ShapePose& PA = ctx.poses_[pair.a];
  const CollisionContext::ShapePose& PB = ctx.poses_[pair.b];
  // Pre-test: bounding sphere vs bounding sphere, or (static b) a's bounding sphere vs b's local box.
  if (pair.b_static) {
    const CollisionShape& B = shapes_[pair.b];
    const Eigen::Vector3d c = PB.R.transpose() * (PA.c - PB.p) - B.box_center;
    if (narrow::pointBoxDistance2(c, B.box_half) > reach2) return false;
  } else if ((PA.c - PB.c).squaredNorm() > reach2) {
    return false;
  }
  if (pair.narrow != narrow::kGjk) count.narrow(false);
  const std::uint16_t ia = pair.swapped ? pair.b : pair.a;
  const std::uint16_t ib = pair.swapped ? pair.a : pair.b;
  const CollisionShape& A = shapes_[ia];
  const CollisionShape& B = shapes_[ib];
  const CollisionContext::ShapePose& QA = ctx.poses_[ia];
  const CollisionContext::ShapePose& QB = ctx.poses_[ib];
  switch (pair.narrow) {
    case narrow::kSphereSphere: {
      const double r = A.radius + B.radius + pad;
      return (QA.p - QB.p).squaredNorm() <= r * r;
    }
    case narrow::kSphereBox: {
      const Eigen::Vector3d p = QB.R.transpose() * (QA.p - QB.p);
      const double r = A.radius + pad;
      return narrow::pointBoxDistance2(p, B.half_extents) <= r * r;
    }
    case narrow::kSphereCylinder: {
      const Eigen::Vector3d p = QB.R.transpose() * (QA.p - QB.p);
      return narrow::pointCylinderDistance(p, B.radius, B.half_length) <= A.radius + pad;
    }
    default: {
      // The shapes' local boxes (exact bounds) first: separated by more than pad + slack_, the GJK would
      // answer no too.
      if (kBoxFilter && narrow::obbSeparated(QA.R * A.box_center + QA.p, QA.R, A.box_half, QB.R * B.box_center + QB.p, QB.R,
                               B.box_half, pad + slack_))
        return false;
      count.narrow(true);
      const Eigen::Matrix3d R = QA.R.transpose() * QB.R;
      const Eigen::Vector3d t = QA.R.transpose() * (QB.p - QA.p);
      const Eigen::Vector3d guess = A.bound_center - (R * B.bound_center + t);
      const double margin = narrow::coreMargin(A) + narrow::coreMargin(B) + pad;
      return narrow::gjk(narrow::makeCore(A, hull_vertices_), narrow::makeCore(B, hull_vertices_), R, t, guess, margin,
                         true)
          .intersect;
    }
  }
}

bool CollisionWorld::pairWithin(const CandidatePair& pair, const CollisionContext& ctx, double pad,
                               double reach2) const {
  NoCount none;
  return pairWithinT<true>(pair, ctx, pad, reach2, none);
}

bool CollisionWorld::pairCollides(const CandidatePair& pair, const CollisionContext& ctx) const {
  return pairWithin(pair, ctx, padding_, pair.reach2);
}

bool CollisionWorld::pairCollidesUnfiltered(const CandidatePair& pair, const CollisionContext& ctx) const {
  NoCount none;
  return pairWithinT<false>(pair, ctx, padding_, pair.reach2, none);
}

double CollisionWorld::pairDistance(const CandidatePair& pair, const CollisionContext& ctx) const {
  const std::uint16_t ia = pair.swapped ? pair.b : pair.a;
  const std::uint16_t ib = pair.swapped ? pair.a : pair.b;
  const CollisionShape& A = shapes_[ia];
  const CollisionShape& B = shapes_[ib];
  const CollisionContext::ShapePose& QA = ctx.poses_[ia];
  const CollisionContext::ShapePose& QB = ctx.poses_[ib];
  switch (pair.narrow) {
    case narrow::kSphereSphere:
      return std::max(0.0, (QA.p - QB.p).norm() - A.radius - B.radius);
    case narrow::kSphereBox: {
      const Eigen::Vector3d p = QB.R.transpose() * (QA.p - QB.p);
      return std::max(0.0, std::sqrt(narrow::pointBoxDistance2(p, B.half_extents)) - A.radius);
    }
    case narrow::kSphereCylinder: {
      const Eigen::Vector3d p = QB.R.transpose() * (QA.p - QB.p);
      return std::max(0.0, narrow::pointCylinderDistance(p, B.radius, B.half_length) - A.radius);
    }
    default: {
      const Eigen::Matrix3d R = QA.R.transpose() * QB.R;
      const Eigen::Vector3d t = QA.R.transpose() * (QB.p - QA.p);
      const Eigen::Vector3d guess = A.bound_center - (R * B.bound_center + t);
      const double margin = narrow::coreMargin(A) + narrow::coreMargin(B);
      const auto r = narrow::gjk(narrow::makeCore(A, hull_vertices_), narrow::makeCore(B, hull_vertices_), R, t, guess,
                                 margin, false);
      return std::max(0.0, r.distance - margin);
    }
  }
}

bool CollisionWorld::bodiesMayTouch(const CandidateBodyPair& bp, const CollisionContext& ctx) const {
  const Eigen::Vector3d& ca = ctx.body_c_[bp.a];
  if (bp.b_static) {
    // Obstacles are single shapes: a's body sphere against the obstacle's box.
    const CollisionShape& B = shapes_[pairs_[bp.begin].b];
    const CollisionContext::ShapePose& PB = ctx.poses_[pairs_[bp.begin].b];
    const Eigen::Vector3d c = PB.R.transpose() * (ca - PB.p) - B.box_center;
    return narrow::pointBoxDistance2(c, B.box_half) <= bp.reach2;
  }
  return (ca - ctx.body_c_[bp.b]).squaredNorm() <= bp.reach2;
}

bool CollisionWorld::bodyPairCollides(const CandidateBodyPair& bp, const CollisionContext& ctx) const {
  if (!bodiesMayTouch(bp, ctx)) return false;
  for (std::uint32_t i = bp.begin; i < bp.end; ++i)
    if (pairCollides(pairs_[i], ctx)) return true;
  return false;
}

template <class Counter>
bool CollisionWorld::lazyBodyPair(std::uint32_t k, CollisionContext& ctx, Counter& count) const {
  // bodyPairCollides, posing the two bodies' shapes only when the body pre-test passes.
  const CandidateBodyPair& bp = body_pairs_[k];
  count.bodyPretest();
  if (!bodiesMayTouch(bp, ctx)) return false;
  return lazyShapePairs(bp, ctx, count);
}

template <class Counter>
bool CollisionWorld::lazyShapePairs(const CandidateBodyPair& bp, CollisionContext& ctx, Counter& count) const {
  count.bodyPassed();
  for (const std::uint16_t b : {bp.a, bp.b}) {
    if (b < first_obstacle_body_ && ctx.posed_[b] != ctx.epoch_) {
      poseBody(b, ctx);
      ctx.posed_[b] = ctx.epoch_;
      count.posed();
    }
  }
  for (std::uint32_t i = bp.begin; i < bp.end; ++i)
    if (pairWithinT<true>(pairs_[i], ctx, padding_, pairs_[i].reach2, count)) return true;
  return false;
}

template <class Counter>
bool CollisionWorld::validImpl(const Eigen::Ref<const VectorX>& q_left, const Eigen::Ref<const VectorX>& q_right,
                               CollisionContext& ctx, Counter& count) const {
  linkPoses(q_left, q_right, ctx);
  ctx.all_posed_ = false;
  if (++ctx.epoch_ == 0) {  // wrapped: forget every mark
    std::fill(ctx.posed_.begin(), ctx.posed_.end(), 0u);
    ctx.epoch_ = 1;
  }
  const std::uint32_t n = static_cast<std::uint32_t>(body_pairs_.size());
  if (n == 0) return true;
  // The pair that collided last, then the greedy prefix, then the rest: every pair is reached once, and the
  // answer (any pair colliding) does not depend on the order.
  const std::uint32_t first = ctx.last_hit_ < n ? ctx.last_hit_ : 0;
  if (lazyBodyPair(first, ctx, count)) return false;
  for (std::uint32_t k = 0; k < prefix_; ++k) {
    if (k == first || !lazyBodyPair(k, ctx, count)) continue;
    ctx.last_hit_ = k;
    return false;
  }
  const Eigen::Vector3d* centre = ctx.body_c_.data();
  for (const MovingPair& p : moving_rest_) {
    count.bodyPretest();
    if ((centre[p.a] - centre[p.b]).squaredNorm() > p.reach2) continue;  // bodyPairCollides' pre-test
    if (p.k == first || !lazyShapePairs(body_pairs_[p.k], ctx, count)) continue;
    ctx.last_hit_ = p.k;
    return false;
  }
  // Each moving body's sphere down the obstacle hierarchy; at a leaf, the body pair's exact pre-test.
  std::int32_t stack[64];
  for (const SceneRow& row : scene_rows_) {
    const Eigen::Vector3d& c = ctx.body_c_[row.body];
    const std::uint32_t* pair_of = scene_pair_.data() + static_cast<std::size_t>(row.row) * num_obstacles_;
    int top = 0;
    std::int32_t node = 0;
    for (;;) {
      const BvhNode& nd = bvh_[static_cast<std::size_t>(node)];
      count.bvhNode();
      const double ex = std::max(std::max(nd.lo[0] - c.x(), c.x() - nd.hi[0]), 0.0);
      const double ey = std::max(std::max(nd.lo[1] - c.y(), c.y() - nd.hi[1]), 0.0);
      const double ez = std::max(std::max(nd.lo[2] - c.z(), c.z() - nd.hi[2]), 0.0);
      if (!(ex * ex + ey * ey + ez * ez > row.reach2)) {  // NaN centres go on to the exact tests
        if (nd.left >= 0) {
          stack[top++] = nd.right;
          node = nd.left;
          continue;
        }
        const std::uint32_t k = pair_of[-1 - nd.left];
        if (k != kNoPair && k != first && lazyBodyPair(k, ctx, count)) {
          ctx.last_hit_ = k;
          return false;
        }
      }
      if (top == 0) break;
      node = stack[--top];
    }
  }
  return true;
}

bool CollisionWorld::isValid(const Eigen::Ref<const VectorX>& q_left, const Eigen::Ref<const VectorX>& q_right,
                             CollisionContext& ctx) const {
  NoCount none;
  return validImpl(q_left, q_right, ctx, none);
}

bool CollisionWorld::isValidCounted(const Eigen::Ref<const VectorX>& q_left, const Eigen::Ref<const VectorX>& q_right,
                                    CollisionContext& ctx, CheckCounts& counts) const {
  Counting c{counts};
  return validImpl(q_left, q_right, ctx, c);
}

bool CollisionWorld::isClear(const Eigen::Ref<const VectorX>& q_left, const Eigen::Ref<const VectorX>& q_right,
                             CollisionContext& ctx, double moving_distance, double scene_distance) const {
  updatePoses(q_left, q_right, ctx);
  return isClearAt(ctx, moving_distance, scene_distance);
}

bool CollisionWorld::isClearAt(const CollisionContext& ctx, double moving_distance, double scene_distance) const {
  for (const CandidateBodyPair& bp : body_pairs_) {
    const double distance = bp.cls == PairClass::kScene ? scene_distance : moving_distance;
    const Eigen::Vector3d& ca = ctx.body_c_[bp.a];
    const double ra = bodies_[bp.a].bound_radius;
    if (bp.b_static) {
      const CollisionShape& B = shapes_[pairs_[bp.begin].b];
      const CollisionContext::ShapePose& PB = ctx.poses_[pairs_[bp.begin].b];
      const Eigen::Vector3d c = PB.R.transpose() * (ca - PB.p) - B.box_center;
      if (narrow::pointBoxDistance2(c, B.box_half) > (ra + distance) * (ra + distance)) continue;
    } else {
      const double reach = ra + bodies_[bp.b].bound_radius + distance;
      if ((ca - ctx.body_c_[bp.b]).squaredNorm() > reach * reach) continue;
    }
    for (std::uint32_t i = bp.begin; i < bp.end; ++i) {
      const CandidatePair& p = pairs_[i];
      const double rA = shapes_[p.a].bound_radius + distance;
      const double reach = p.b_static ? rA : rA + shapes_[p.b].bound_radius;
      if (pairWithin(p, ctx, distance, reach * reach)) return false;
    }
  }
  return true;
}

BodyPairReport CollisionWorld::describe(const CandidatePair& p) const {
  const CollisionShape& A = shapes_[p.a];
  const CollisionShape& B = shapes_[p.b];
  return BodyPairReport{bodies_[static_cast<std::size_t>(A.body)].name, bodies_[static_cast<std::size_t>(B.body)].name,
                        A.name, B.name, p.cls};
}

void CollisionWorld::check(const Eigen::Ref<const VectorX>& q_left, const Eigen::Ref<const VectorX>& q_right,
                           CollisionContext& ctx, CollisionReport& report, ReportMode mode) const {
  report.in_collision = false;
  report.pairs.clear();
  updatePoses(q_left, q_right, ctx);
  for (const CandidatePair& p : pairs_) {
    if (!pairCollides(p, ctx)) continue;
    report.in_collision = true;
    const BodyPairReport r = describe(p);
    // One entry per body pair (several shapes of one body may touch the same obstacle).
    bool seen = false;
    for (const auto& e : report.pairs) seen = seen || (e.first == r.first && e.second == r.second);
    if (!seen) report.pairs.push_back(r);
    if (mode == ReportMode::kFirst) return;
  }
}

DistanceReport CollisionWorld::minimumDistance(const Eigen::Ref<const VectorX>& q_left,
                                               const Eigen::Ref<const VectorX>& q_right, CollisionContext& ctx,
                                               PairClassMask classes) const {
  updatePoses(q_left, q_right, ctx);
  DistanceReport out;
  out.distance = std::numeric_limits<double>::infinity();
  const CandidatePair* best = nullptr;
  for (const CandidatePair& p : pairs_) {
    if ((static_cast<PairClassMask>(p.cls) & classes) == 0) continue;
    const CollisionContext::ShapePose& PA = ctx.poses_[p.a];
    // Lower bound from the bounding spheres / box: skip pairs that cannot beat the current best.
    double lower = 0.0;
    if (p.b_static) {
      const CollisionShape& B = shapes_[p.b];
      const CollisionContext::ShapePose& PB = ctx.poses_[p.b];
      const Eigen::Vector3d c = PB.R.transpose() * (PA.c - PB.p) - B.box_center;
      lower = std::sqrt(narrow::pointBoxDistance2(c, B.box_half)) - shapes_[p.a].bound_radius;
    } else {
      lower = (PA.c - ctx.poses_[p.b].c).norm() - shapes_[p.a].bound_radius - shapes_[p.b].bound_radius;
    }
    if (lower >= out.distance) continue;
    const double d = pairDistance(p, ctx);
    if (d < out.distance) {
      out.distance = d;
      best = &p;
    }
  }
  if (best != nullptr) {
    out.valid = true;
    out.pair = describe(*best);
  } else {
    out.distance = 0.0;
  }
  return out;
}

}  // namespace duet
