#include "duet/kinematics/ik_factory.hpp"

#include <stdexcept>

#include "duet/kinematics/ik_iiwa.hpp"
#include "duet/kinematics/ik_ur5.hpp"

namespace duet {

const char* to_string(IkMethod m) {
  switch (m) {
    case IkMethod::kAuto: return "auto";
    case IkMethod::kDls: return "dls";
  }
  return "?";
}

std::unique_ptr<IkSolver> makeIkSolver(std::shared_ptr<const RobotModel> model, const IkFactorySettings& settings) {
  if (!model) throw std::invalid_argument("makeIkSolver: null model");
  if (settings.method == IkMethod::kAuto) {
    if (Ur5IkSolver::matches(*model)) return std::make_unique<Ur5IkSolver>(std::move(model));
    if (IiwaIkSolver::matches(*model)) return std::make_unique<IiwaIkSolver>(std::move(model), settings.iiwa_psi_samples);
  }
  return std::make_unique<DlsIkSolver>(std::move(model), settings.dls);
}

}  // namespace duet
