#include "duet/collision/fcl_reference.hpp"

#include <algorithm>
#include <limits>

#include <fcl/fcl.h>

namespace duet {

struct FclReferenceChecker::Impl {
  const CollisionWorld* world = nullptr;
  std::vector<std::unique_ptr<fcl::CollisionObjectd>> objects;       // one per world shape
  std::vector<std::unique_ptr<fcl::CollisionObjectd>> mesh_objects;  // triangle BVH (hull/box) or nullptr
  std::vector<int> body_of;

  void setPoses(const Eigen::Ref<const VectorX>& q_left, const Eigen::Ref<const VectorX>& q_right) {
    const auto& shapes = world->shapes();
    for (std::size_t i = 0; i < shapes.size(); ++i) {
      const CollisionShape& s = shapes[i];
      Eigen::Isometry3d X_WS = s.X_PS;
      if (s.arm >= 0) {
        const ArmSetup& arm = world->setup().arms[s.arm];
        X_WS = arm.X_WB * arm.model->forwardKinematics(s.arm == 0 ? q_left : q_right, s.link) * s.X_PS;
      }
      const fcl::Transform3d tf(X_WS.matrix());
      objects[i]->setTransform(tf);
      objects[i]->computeAABB();
      if (mesh_objects[i]) {
        mesh_objects[i]->setTransform(tf);
        mesh_objects[i]->computeAABB();
      }
    }
  }

  bool collide(std::size_t i, std::size_t j) {
    fcl::CollisionRequestd request;
    fcl::CollisionResultd result;
    return fcl::collide(objects[i].get(), objects[j].get(), request, result) > 0;
  }
};

namespace {

std::shared_ptr<fcl::BVHModel<fcl::OBBRSSd>> triangleModel(const std::vector<Eigen::Vector3d>& v,
                                                           const std::vector<std::array<int, 3>>& t) {
  auto m = std::make_shared<fcl::BVHModel<fcl::OBBRSSd>>();
  std::vector<fcl::Triangle> tris;
  for (const auto& tr : t)
    tris.emplace_back(static_cast<std::size_t>(tr[0]), static_cast<std::size_t>(tr[1]), static_cast<std::size_t>(tr[2]));
  m->beginModel();
  m->addSubModel(v, tris);
  m->endModel();
  return m;
}

}  // namespace

FclReferenceChecker::FclReferenceChecker(const CollisionWorld& world) : impl_(std::make_unique<Impl>()) {
  impl_->world = &world;
  for (const CollisionShape& s : world.shapes()) {
    std::shared_ptr<fcl::CollisionGeometryd> g;
    std::shared_ptr<fcl::CollisionGeometryd> mesh;
    switch (s.kind) {
      case CollisionShape::Kind::kSphere:
        g = std::make_shared<fcl::Sphered>(s.radius);
        break;
      case CollisionShape::Kind::kBox: {
        g = std::make_shared<fcl::Boxd>(2.0 * s.half_extents);
        std::vector<Eigen::Vector3d> v;
        for (int k = 0; k < 8; ++k)
          v.emplace_back((k & 1) ? s.half_extents.x() : -s.half_extents.x(), (k & 2) ? s.half_extents.y() : -s.half_extents.y(),
                         (k & 4) ? s.half_extents.z() : -s.half_extents.z());
        // 12 triangles of the box surface (orientation is irrelevant for distance).
        const std::vector<std::array<int, 3>> t = {{0, 1, 3}, {0, 3, 2}, {4, 6, 7}, {4, 7, 5}, {0, 4, 5}, {0, 5, 1},
                                                   {2, 3, 7}, {2, 7, 6}, {0, 2, 6}, {0, 6, 4}, {1, 5, 7}, {1, 7, 3}};
        mesh = triangleModel(v, t);
        break;
      }
      case CollisionShape::Kind::kCylinder:
        g = std::make_shared<fcl::Cylinderd>(s.radius, 2.0 * s.half_length);
        break;
      case CollisionShape::Kind::kHull: {
        auto verts = std::make_shared<std::vector<Eigen::Vector3d>>(world.hullVertices().begin() + s.hull_begin,
                                                                    world.hullVertices().begin() + s.hull_begin + s.hull_count);
        auto faces = std::make_shared<std::vector<int>>();
        std::vector<std::array<int, 3>> tris;
        for (int k = 0; k < s.tri_count; ++k) {
          const auto& tr = world.hullTriangles()[static_cast<std::size_t>(s.tri_begin + k)];
          faces->insert(faces->end(), {3, tr[0], tr[1], tr[2]});
          tris.push_back(tr);
        }
        g = std::make_shared<fcl::Convexd>(verts, s.tri_count, faces);
        mesh = triangleModel(*verts, tris);
        break;
      }
    }
    impl_->objects.push_back(std::make_unique<fcl::CollisionObjectd>(g));
    impl_->mesh_objects.push_back(mesh ? std::make_unique<fcl::CollisionObjectd>(mesh) : nullptr);
    impl_->body_of.push_back(s.body);
  }
}

FclReferenceChecker::~FclReferenceChecker() = default;
FclReferenceChecker::FclReferenceChecker(FclReferenceChecker&&) noexcept = default;
FclReferenceChecker& FclReferenceChecker::operator=(FclReferenceChecker&&) noexcept = default;

std::vector<std::pair<int, int>> FclReferenceChecker::collidingBodies(const Eigen::Ref<const VectorX>& q_left,
                                                                      const Eigen::Ref<const VectorX>& q_right) {
  impl_->setPoses(q_left, q_right);
  std::vector<std::pair<int, int>> out;
  const std::size_t n = impl_->objects.size();
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = i + 1; j < n; ++j) {
      int bi = impl_->body_of[i];
      int bj = impl_->body_of[j];
      if (impl_->world->isAllowed(bi, bj)) continue;
      if (!impl_->collide(i, j)) continue;
      if (bi > bj) std::swap(bi, bj);
      if (std::find(out.begin(), out.end(), std::make_pair(bi, bj)) == out.end()) out.emplace_back(bi, bj);
    }
  }
  std::sort(out.begin(), out.end());
  return out;
}

bool FclReferenceChecker::isValidBaseline(const Eigen::Ref<const VectorX>& q_left, const Eigen::Ref<const VectorX>& q_right) {
  impl_->setPoses(q_left, q_right);
  for (const CandidatePair& p : impl_->world->candidatePairs()) {
    const auto& a = impl_->objects[p.a];
    const auto& b = impl_->objects[p.b];
    if (!a->getAABB().overlap(b->getAABB())) continue;
    if (impl_->collide(p.a, p.b)) return false;
  }
  return true;
}

double FclReferenceChecker::meshDistance(const Eigen::Ref<const VectorX>& q_left, const Eigen::Ref<const VectorX>& q_right,
                                         PairClassMask classes) {
  impl_->setPoses(q_left, q_right);
  double best = std::numeric_limits<double>::infinity();
  for (const CandidatePair& p : impl_->world->candidatePairs()) {
    if ((static_cast<PairClassMask>(p.cls) & classes) == 0) continue;
    if (impl_->collide(p.a, p.b)) return 0.0;
    fcl::DistanceRequestd request;
    request.enable_nearest_points = false;
    fcl::DistanceResultd result;
    const bool meshes = impl_->mesh_objects[p.a] && impl_->mesh_objects[p.b];
    if (meshes) {
      fcl::distance(impl_->mesh_objects[p.a].get(), impl_->mesh_objects[p.b].get(), request, result);
    } else {
      fcl::distance(impl_->objects[p.a].get(), impl_->objects[p.b].get(), request, result);
    }
    best = std::min(best, result.min_distance);
  }
  return best;
}

}  // namespace duet
