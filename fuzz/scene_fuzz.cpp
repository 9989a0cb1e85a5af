// libFuzzer target: scene JSON -> Scene (loadScene), which also loads and hulls every mesh obstacle (the mesh
// loader as reached from a scene). The input is written to <scratch>/scenes/input.json next to links to the
// shipped urdf/ and meshes/.
#include "duet/collision/scene.hpp"
#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace duet;
  const std::string path = fuzz::writeInput("scenes/input.json", data, size);
  auto loaded = loadScene(path);
  if (!loaded.ok()) {
    fuzz::require(!loaded.error().message.empty());
    return 0;
  }
  for (const PlacedShape& o : loaded.value().obstacles) {
    fuzz::require(!o.name.empty());
    fuzz::require(o.X_PS.matrix().allFinite());
  }
  return 0;
}
