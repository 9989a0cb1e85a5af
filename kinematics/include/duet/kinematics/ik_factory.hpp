#pragma once
/// Picks the IK solver for a robot model: the closed-form UR5 or iiwa14 solver when the model's kinematics
/// match them (checked numerically by comparing forward kinematics on fixed configurations, never by names),
/// damped least squares otherwise.
#include <memory>

#include "duet/kinematics/ik_dls.hpp"
#include "duet/kinematics/ik_solver.hpp"

namespace duet {

/// Which solver makeIkSolver may choose.
enum class IkMethod {
  kAuto,  ///< analytic when the kinematics match, else DLS
  kDls,   ///< always DLS
};
const char* to_string(IkMethod m);

/// Settings of makeIkSolver.
struct IkFactorySettings {
  IkMethod method = IkMethod::kAuto;
  DlsSettings dls;        ///< used when DLS is chosen
  int iiwa_psi_samples = 8;  ///< psi grid of IiwaIkSolver::solveAll (x 8 branches, capped at kMaxIkSolutions)
};

/// A solver for `model` (throws std::invalid_argument on a null model). Not a hot path (FK checks, allocation).
std::unique_ptr<IkSolver> makeIkSolver(std::shared_ptr<const RobotModel> model, const IkFactorySettings& settings = {});

}  // namespace duet
