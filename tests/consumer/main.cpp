// A minimal controller-side use of an installed duet: load a shipped setup from the package's robots
// directory (duet_ROBOTS_DIR, compiled in by CMakeLists.txt), build the bimanual system and check its size.
#include <duet/engine/problem.hpp>
#include <iostream>

int main() {
  const std::string robots = CONSUMER_ROBOTS_DIR;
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
  std::cout << "duet consumer: robots " << robots << ", " << sys.dof() << " joints, leader "
            << duet::to_string(sys.leader()) << "\n";
  return sys.dof() == 12 ? 0 : 1;
}
