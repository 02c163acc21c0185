// Fuzz target: the scene parser and both depth-map decoders over arbitrary bytes.
// Properties: never crashes or throws; an accepted scene has a valid camera and finite
// poses; an accepted depth map holds exactly width x height values; a rejection names
// the input.
#include <cstdint>
#include <string_view>

#include "fuzz_require.hpp"

#include "arkiosk/world/depth_map_io.hpp"
#include "arkiosk/render/scene.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace arkiosk;
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  // Mesh files resolve against a folder that does not exist, so nothing is read from disk.
  const auto scene = render::parse_scene(bytes, "fuzz.json", "/nonexistent-arkiosk-fuzz");
  if (scene) {
    fuzz_require(scene->intrinsics.fx > 0 && scene->size.width > 0, "the camera is valid");
    fuzz_require(scene->T_world_camera.matrix().allFinite(), "the camera pose is finite");
    for (const auto& o : scene->virtual_objects) fuzz_require(o.T_world_object.matrix().allFinite(), "poses are finite");
  } else {
    fuzz_require(scene.error().message.find("fuzz.json") != std::string::npos ||
                     scene.error().message.find("/nonexistent-arkiosk-fuzz") != std::string::npos,
                 "a scene error names the input");
  }
  for (const char* name : {"fuzz.akd", "fuzz.png"}) {
    const auto d = world::decode_depth_map(bytes, name);
    if (d) {
      fuzz_require(d->z_m.size() == static_cast<std::size_t>(d->size.width) * static_cast<std::size_t>(d->size.height),
                   "values match the size");
    } else {
      fuzz_require(d.error().message.find(name) != std::string::npos, "a depth-map error names the input");
    }
  }
  return 0;
}
