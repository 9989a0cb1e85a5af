// URDF -> RobotModel. urdfdom is used only here. Its diagnostics go through console_bridge, which would print
// to the terminal; they are captured instead and folded into the LoadError so the library never prints.
#include <console_bridge/console.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <optional>
#include <filesystem>
#include <fstream>
#include <limits>
#include <mutex>
#include <sstream>
#include <urdf_parser/urdf_parser.h>

#include "duet/kinematics/robot_model.hpp"

namespace duet {
namespace {

class CapturingHandler : public console_bridge::OutputHandler {
 public:
  void log(const std::string& text, console_bridge::LogLevel level, const char*, int) override {
    if (level >= console_bridge::CONSOLE_BRIDGE_LOG_WARN) {
      if (!messages.empty()) messages += "; ";
      messages += text;
    }
  }
  std::string messages;
};

std::mutex g_console_mutex;  // console_bridge's handler is process-global

Eigen::Isometry3d toIsometry(const urdf::Pose& pose) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  Eigen::Quaterniond quat(pose.rotation.w, pose.rotation.x, pose.rotation.y, pose.rotation.z);
  X.linear() = quat.normalized().toRotationMatrix();
  X.translation() = Eigen::Vector3d(pose.position.x, pose.position.y, pose.position.z);
  return X;
}

bool finitePose(const urdf::Pose& p) {
  return std::isfinite(p.position.x) && std::isfinite(p.position.y) && std::isfinite(p.position.z) &&
         std::isfinite(p.rotation.x) && std::isfinite(p.rotation.y) && std::isfinite(p.rotation.z) &&
         std::isfinite(p.rotation.w);
}

std::string poseText(const urdf::Pose& p) {
  std::ostringstream s;
  s << "xyz " << p.position.x << " " << p.position.y << " " << p.position.z << ", quat " << p.rotation.x << " "
    << p.rotation.y << " " << p.rotation.z << " " << p.rotation.w;
  return s.str();
}

std::string resolveMeshPath(const std::string& filename, const std::string& base_dir) {
  std::string f = filename;
  if (f.rfind("file://", 0) == 0) f = f.substr(7);
  std::filesystem::path path(f);
  if (path.is_relative()) path = std::filesystem::path(base_dir) / path;
  return path.lexically_normal().string();
}

}  // namespace

Expected<RobotModel> RobotModel::fromUrdfFile(const std::string& path, const std::string& base_link,
                                              const std::string& tip_link) {
  std::ifstream in(path);
  if (!in) return LoadError{path, "", "", "cannot open URDF file"};
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string dir = std::filesystem::path(path).parent_path().string();
  return fromUrdfString(ss.str(), base_link, tip_link, path, dir.empty() ? "." : dir);
}

Expected<RobotModel> RobotModel::fromUrdfString(const std::string& xml, const std::string& base_link,
                                                const std::string& tip_link, const std::string& source_name,
                                                const std::string& base_dir) {
  urdf::ModelInterfaceSharedPtr urdf_model;
  {
    std::lock_guard<std::mutex> lock(g_console_mutex);
    CapturingHandler handler;
    console_bridge::useOutputHandler(&handler);
    try {
      urdf_model = urdf::parseURDF(xml);
    } catch (const std::exception& e) {
      handler.messages += std::string(handler.messages.empty() ? "" : "; ") + e.what();
      urdf_model.reset();
    }
    console_bridge::restorePreviousOutputHandler();
    if (!urdf_model)
      return LoadError{source_name, "robot", "", "malformed URDF: " + (handler.messages.empty() ? std::string("parse failed") : handler.messages)};
  }
  // urdfdom links own their children and see their parent weakly; a joint whose parent is its own child (or a
  // longer joint cycle, which urdfdom accepts) makes links own themselves, and the model would leak on every
  // such file. Cut the child lists on every exit (nothing below needs them after the chain is built).
  struct CycleBreaker {
    const urdf::ModelInterfaceSharedPtr& m;
    ~CycleBreaker() {
      for (auto& entry : m->links_) {
        if (!entry.second) continue;
        entry.second->child_links.clear();
        entry.second->child_joints.clear();
      }
    }
  } cycle_breaker{urdf_model};

  auto base = urdf_model->getLink(base_link);
  if (!base) return LoadError{source_name, "base link", base_link, "no such link"};
  auto tip = urdf_model->getLink(tip_link);
  if (!tip) return LoadError{source_name, "tip link", tip_link, "no such link"};

  // Walk up from the tip to the base (bounded by the link count, so a malformed cyclic tree cannot hang us).
  std::vector<urdf::JointConstSharedPtr> chain;  // tip -> base order for now
  std::vector<std::string> chain_links{tip->name};
  {
    urdf::LinkConstSharedPtr l = tip;
    std::size_t guard = 0;
    while (l->name != base_link) {
      if (++guard > urdf_model->links_.size())
        return LoadError{source_name, "link '" + l->name + "'", "", "joint cycle in the kinematic tree"};
      if (!l->parent_joint)
        return LoadError{source_name, "tip link", tip_link, "is not below base link '" + base_link + "'"};
      chain.push_back(l->parent_joint);
      l = urdf_model->getLink(l->parent_joint->parent_link_name);
      if (!l) return LoadError{source_name, "joint '" + chain.back()->name + "'/parent", chain.back()->parent_link_name, "no such link"};
      chain_links.push_back(l->name);
    }
  }
  std::reverse(chain.begin(), chain.end());
  std::reverse(chain_links.begin(), chain_links.end());

  RobotModel model;
  model.name_ = urdf_model->getName();
  const double kInf = std::numeric_limits<double>::infinity();

  // Collision shapes of a URDF link, validated.
  auto collectShapes = [&](const urdf::Link& link, std::vector<PlacedShape>& out) -> std::optional<LoadError> {
    int k = 0;
    for (const auto& c : link.collision_array) {
      const std::string field = "link '" + link.name + "'/collision[" + std::to_string(k++) + "]";
      if (!c || !c->geometry) return LoadError{source_name, field, "", "collision element without geometry"};
      if (!finitePose(c->origin)) return LoadError{source_name, field + "/origin", poseText(c->origin), "non-finite origin"};
      PlacedShape ps;
      ps.name = link.name + (c->name.empty() ? "" : "/" + c->name);
      ps.X_PS = toIsometry(c->origin);
      switch (c->geometry->type) {
        case urdf::Geometry::BOX: {
          const auto& b = static_cast<const urdf::Box&>(*c->geometry);
          ps.shape.type = Shape::Type::kBox;
          ps.shape.box_size = Eigen::Vector3d(b.dim.x, b.dim.y, b.dim.z);
          if (!(ps.shape.box_size.minCoeff() > 0.0) || !ps.shape.box_size.allFinite())
            return LoadError{source_name, field + "/box/size", poseText(c->origin), "box sizes must be finite and > 0"};
          break;
        }
        case urdf::Geometry::SPHERE: {
          const auto& s = static_cast<const urdf::Sphere&>(*c->geometry);
          ps.shape.type = Shape::Type::kSphere;
          ps.shape.radius = s.radius;
          if (!(s.radius > 0.0) || !std::isfinite(s.radius))
            return LoadError{source_name, field + "/sphere/radius", std::to_string(s.radius), "radius must be finite and > 0"};
          break;
        }
        case urdf::Geometry::CYLINDER: {
          const auto& cy = static_cast<const urdf::Cylinder&>(*c->geometry);
          ps.shape.type = Shape::Type::kCylinder;
          ps.shape.radius = cy.radius;
          ps.shape.length = cy.length;
          if (!(cy.radius > 0.0) || !(cy.length > 0.0) || !std::isfinite(cy.radius) || !std::isfinite(cy.length))
            return LoadError{source_name, field + "/cylinder", std::to_string(cy.radius) + " " + std::to_string(cy.length),
                             "radius and length must be finite and > 0"};
          break;
        }
        case urdf::Geometry::MESH: {
          const auto& m = static_cast<const urdf::Mesh&>(*c->geometry);
          if (m.filename.rfind("package://", 0) == 0)
            return LoadError{source_name, field + "/mesh/filename", m.filename,
                             "package:// URIs are not supported; use a path relative to the URDF"};
          ps.shape.type = Shape::Type::kMesh;
          ps.shape.mesh_file = resolveMeshPath(m.filename, base_dir);
          ps.shape.mesh_scale = Eigen::Vector3d(m.scale.x, m.scale.y, m.scale.z);
          if (!ps.shape.mesh_scale.allFinite() || !(ps.shape.mesh_scale.minCoeff() > 0.0))
            return LoadError{source_name, field + "/mesh/scale", m.filename, "scale must be finite and > 0"};
          break;
        }
      }
      out.push_back(std::move(ps));
    }
    return std::nullopt;
  };

  // Adds `link` and, recursively, every off-chain child attached by a fixed joint.
  std::function<std::optional<LoadError>(const urdf::Link&, int, const Eigen::Isometry3d&, bool)> addLink;
  addLink = [&](const urdf::Link& link, int joint, const Eigen::Isometry3d& X_JL, bool on_chain) -> std::optional<LoadError> {
    // urdfdom accepts a cycle of fixed joints and a link named as the child of two joints; following either
    // would recurse forever or add the link twice.
    if (model.linkIndex(link.name) >= 0)
      return LoadError{source_name, "link '" + link.name + "'", "",
                       "reached twice through fixed joints (a joint cycle or a link with two parent joints)"};
    LinkInfo info;
    info.name = link.name;
    info.joint = joint;
    info.X_JL = X_JL;
    info.on_chain = on_chain;
    if (auto err = collectShapes(link, info.collision)) return err;
    model.links_.push_back(std::move(info));
    for (const auto& cj : link.child_joints) {
      if (cj->type != urdf::Joint::FIXED) continue;
      if (std::find(chain_links.begin(), chain_links.end(), cj->child_link_name) != chain_links.end()) continue;
      if (!finitePose(cj->parent_to_joint_origin_transform))
        return LoadError{source_name, "joint '" + cj->name + "'/origin", poseText(cj->parent_to_joint_origin_transform), "non-finite origin"};
      auto child = urdf_model->getLink(cj->child_link_name);
      if (!child) return LoadError{source_name, "joint '" + cj->name + "'/child", cj->child_link_name, "no such link"};
      if (auto err = addLink(*child, joint, X_JL * toIsometry(cj->parent_to_joint_origin_transform), false)) return err;
    }
    return std::nullopt;
  };

  if (auto err = addLink(*base, -1, Eigen::Isometry3d::Identity(), true)) return *err;
  Eigen::Isometry3d X_acc = Eigen::Isometry3d::Identity();  // since the last moving joint's output frame
  int current_joint = -1;
  for (std::size_t k = 0; k < chain.size(); ++k) {
    const urdf::Joint& j = *chain[k];
    const std::string field = "joint '" + j.name + "'";
    if (!finitePose(j.parent_to_joint_origin_transform))
      return LoadError{source_name, field + "/origin", poseText(j.parent_to_joint_origin_transform), "non-finite origin"};
    X_acc = X_acc * toIsometry(j.parent_to_joint_origin_transform);
    if (j.type == urdf::Joint::FIXED) {
      // fold
    } else if (j.type == urdf::Joint::REVOLUTE || j.type == urdf::Joint::CONTINUOUS || j.type == urdf::Joint::PRISMATIC) {
      if (model.joints_.size() >= static_cast<std::size_t>(kMaxDof))
        return LoadError{source_name, field, "", "more than " + std::to_string(kMaxDof) + " moving joints"};
      JointInfo info;
      info.name = j.name;
      info.type = j.type == urdf::Joint::REVOLUTE ? JointType::kRevolute
                  : j.type == urdf::Joint::CONTINUOUS ? JointType::kContinuous : JointType::kPrismatic;
      info.X_PJ = X_acc;
      const Eigen::Vector3d axis(j.axis.x, j.axis.y, j.axis.z);
      if (!axis.allFinite() || axis.norm() < 1e-9)
        return LoadError{source_name, field + "/axis", std::to_string(axis.x()) + " " + std::to_string(axis.y()) + " " + std::to_string(axis.z()),
                         "axis must be finite and non-zero"};
      info.axis = axis.normalized();
      if (std::abs(info.axis.z() - 1.0) < 1e-15) info.axis = Eigen::Vector3d::UnitZ();
      if (!j.limits && info.type != JointType::kContinuous)
        return LoadError{source_name, field + "/limit", "", "missing <limit> on a " + std::string(to_string(info.type)) + " joint"};
      info.velocity = j.limits ? j.limits->velocity : 0.0;
      info.effort = j.limits ? j.limits->effort : 0.0;
      if (!(info.velocity > 0.0) || !std::isfinite(info.velocity))
        return LoadError{source_name, field + "/limit/velocity", std::to_string(info.velocity), "velocity limit must be finite and > 0"};
      if (info.type == JointType::kContinuous) {
        info.lower = -kInf;
        info.upper = kInf;
      } else {
        info.lower = j.limits->lower;
        info.upper = j.limits->upper;
        if (!std::isfinite(info.lower) || !std::isfinite(info.upper) || !(info.lower < info.upper))
          return LoadError{source_name, field + "/limit", std::to_string(info.lower) + " .. " + std::to_string(info.upper),
                           "position limits must be finite with lower < upper"};
      }
      info.acceleration = kInf;
      model.joints_.push_back(std::move(info));
      current_joint = static_cast<int>(model.joints_.size()) - 1;
      X_acc = Eigen::Isometry3d::Identity();
    } else {
      return LoadError{source_name, field + "/type", std::to_string(j.type), "only fixed, revolute, continuous and prismatic joints are supported on the chain"};
    }
    auto child = urdf_model->getLink(j.child_link_name);
    if (auto err = addLink(*child, current_joint, X_acc, true)) return *err;
  }
  model.tip_link_ = model.linkIndex(tip_link);
  model.finalize();
  return model;
}

}  // namespace duet
