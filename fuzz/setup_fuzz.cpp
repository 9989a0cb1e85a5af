// libFuzzer target: setup JSON -> BimanualSetup (loadBimanualSetup). The input is written to
// <scratch>/setups/input.json next to links to the shipped urdf/ and meshes/, so the seeds' relative URDF paths
// load the real arms. Accepted setups get a tool pose of each arm.
#include "duet/kinematics/setup.hpp"
#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace duet;
  const std::string path = fuzz::writeInput("setups/input.json", data, size);
  auto loaded = loadBimanualSetup(path);
  if (!loaded.ok()) {
    fuzz::require(!loaded.error().message.empty());
    return 0;
  }
  const BimanualSetup& setup = loaded.value();
  fuzz::require(!setup.transforms.empty());
  for (const Arm arm : {Arm::kLeft, Arm::kRight}) {
    const ArmSetup& a = setup.arm(arm);
    fuzz::require(a.model != nullptr);
    const VectorX q = 0.5 * (a.model->samplingLower() + a.model->samplingUpper());
    (void)a.toolPose(q);
  }
  for (const auto& t : setup.transforms) fuzz::require(setup.transform(t.name) != nullptr);
  return 0;
}
