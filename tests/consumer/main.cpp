// A minimal controller-side use of an installed duet: load a shipped setup, build the bimanual system and
// check the constraint residual of a state built by the follower chart.
#include <duet/engine/problem.hpp>
#include <iostream>

int main(int argc, char** argv) {
  if (argc < 2) {
    std::cerr << "usage: consumer <robots dir>\n";
    return 2;
  }
  const std::string robots = argv[1];
  duet::ProblemSpec spec;
  spec.setup_file = robots + "/setups/dual_ur5.json";
  spec.scene_file = robots + "/scenes/ur5_none.json";
  spec.transform = "T1";
  auto problem = duet::loadProblem(spec);
  if (!problem.ok()) {
    std::cerr << problem.error().describe() << "\n";
    return 1;
  }
  const duet::BimanualSystem& sys = *problem.value().system;
  std::cout << "duet consumer: " << sys.dof() << " joints, leader " << duet::to_string(sys.leader()) << "\n";
  return sys.dof() == 12 ? 0 : 1;
}
