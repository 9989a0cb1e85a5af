// libFuzzer target: a query file of the duet program (docs/cli.md) -> cli::parseQuery -> engine loadProblem
// (setup, scene, named or explicit constraint, collision world, system) with the spec `duet plan` builds, then
// the planner settings and endpoints. The input is written to <scratch>/queries/input.json; "robots/..." names
// resolve against the shipped data. Seeds: the shipped single queries.
//
// Two concessions to speed, neither of which skips a loader: the system's reachability box is off (4000 IK
// samples that no byte of the file shapes), and a problem whose (setup, scene, constraint, leader) was already
// built by this process is not built again (mutations of the other fields then cost only the parse).
#include <set>

#include "../tools/duet/query.hpp"
#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace duet;
  const std::string path = fuzz::writeInput("queries/input.json", data, size);
  auto query = cli::parseQuery(path, fuzz::robotsDir().string());
  if (!query.ok()) {
    fuzz::require(!query.error().message.empty());
    return 0;
  }
  const cli::Query& q = query.value();
  fuzz::require(q.time_limit > 0.0 && q.control_rate > 0.0 && q.preimages >= 1);
  (void)cli::makeSettings(q);
  (void)cli::makeEndpoint(q.start);
  (void)cli::makeEndpoint(q.goal);

  ProblemSpec spec;  // as cli::makeProblem builds it
  spec.setup_file = q.setup_file;
  spec.scene_file = q.scene_file;
  spec.transform = q.constraint;
  spec.explicit_X_LR = q.explicit_X_LR;
  spec.leader = q.leader;
  spec.system.reachability_samples = 0;

  static std::set<std::string> built;
  std::string key = spec.setup_file + '\n' + spec.scene_file + '\n' + spec.transform + '\n' +
                    (spec.leader ? to_string(*spec.leader) : "default") + '\n';
  if (spec.explicit_X_LR) {
    const auto& m = spec.explicit_X_LR->matrix();
    key.append(reinterpret_cast<const char*>(m.data()), sizeof(double) * 16);
  }
  if (built.size() > 4096) built.clear();
  if (!built.insert(key).second) return 0;

  auto problem = loadProblem(spec);
  if (!problem.ok()) {
    fuzz::require(!problem.error().message.empty());
    return 0;
  }
  fuzz::require(problem.value().system != nullptr && problem.value().world != nullptr);
  return 0;
}
