// libFuzzer target: a query file of the duet program (docs/cli.md) -> cli::parseQuery -> cli::makeProblem
// (engine loadProblem: setup, scene, collision world, system) -> settings and endpoints, i.e. everything
// `duet plan` does before planning. The input is written to <scratch>/queries/input.json; "robots/..." names
// resolve against the shipped data. Seeds: the shipped single queries.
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
  auto problem = cli::makeProblem(q);
  if (!problem.ok()) {
    fuzz::require(!problem.error().message.empty());
    return 0;
  }
  fuzz::require(problem.value().system != nullptr);
  (void)cli::makeSettings(q);
  (void)cli::makeEndpoint(q.start);
  (void)cli::makeEndpoint(q.goal);
  return 0;
}
