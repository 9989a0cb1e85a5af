// libFuzzer target: URDF text -> RobotModel (RobotModel::fromUrdfString), then FK and a Jacobian of every
// accepted model. Input: a first line "<base_link> <tip_link>", the URDF text after it (seeds: the shipped
// URDFs with the chains the setups use).
#include <sstream>

#include "duet/kinematics/robot_model.hpp"
#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace duet;
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  const auto newline = text.find('\n');
  if (newline == std::string_view::npos) return 0;
  std::istringstream header{std::string(text.substr(0, newline))};
  std::string base_link, tip_link;
  header >> base_link >> tip_link;
  const std::string xml(text.substr(newline + 1));
  const std::string base_dir = (fuzz::robotsDir() / "urdf").string();

  auto loaded = RobotModel::fromUrdfString(xml, base_link, tip_link, "fuzz.urdf", base_dir);
  if (!loaded.ok()) {
    fuzz::require(!loaded.error().message.empty());
    return 0;
  }
  const RobotModel& model = loaded.value();
  // What the loader promises about an accepted chain.
  fuzz::require(model.dof() <= kMaxDof && model.numLinks() >= 1);
  fuzz::require(model.tipLink() >= 0 && model.tipLink() < model.numLinks());
  for (int i = 0; i < model.dof(); ++i) {
    fuzz::require(model.samplingLower()[i] < model.samplingUpper()[i]);
    fuzz::require(model.velocityLimits()[i] > 0.0);
  }
  const VectorX q = 0.5 * (model.samplingLower() + model.samplingUpper());
  std::vector<Eigen::Isometry3d> X_BL(static_cast<std::size_t>(model.numLinks()));
  model.forwardKinematicsAll(q, X_BL.data());
  Matrix6X J;
  model.jacobian(q, J, JacobianFrame::kBody);
  return 0;
}
