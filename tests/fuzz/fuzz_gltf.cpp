// Fuzz target: the glTF 2.0 loader (tinygltf and arkiosk's checks after it) over
// arbitrary bytes, as a .gltf or, with the magic, a .glb. Properties: never crashes or
// throws; an accepted model's indices stay inside its vertices, its parts inside its
// indices and its materials, its positions are finite and its look runs beside them; a
// rejection names the input.
#include <cmath>
#include <cstdint>
#include <string_view>

#include "fuzz_require.hpp"

#include "arkiosk/render/gltf.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace arkiosk;
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  // External buffers and images resolve against a folder that does not exist.
  const auto m = render::parse_gltf(bytes, "fuzz.gltf", "/nonexistent-arkiosk-fuzz");
  if (!m) {
    fuzz_require(m.error().message.rfind("fuzz.gltf: ", 0) == 0, "a glTF error names the input");
    return 0;
  }
  const std::size_t vertices = m->mesh.positions.size();
  fuzz_require(m->mesh.normals.size() == vertices && m->look.uv.size() == vertices &&
                   m->look.colours.size() == vertices, "attributes run beside the positions");
  for (const auto& p : m->mesh.positions) fuzz_require(p.allFinite(), "positions are finite");
  for (const auto& n : m->mesh.normals) fuzz_require(n.allFinite(), "normals are finite");
  for (std::uint32_t i : m->mesh.indices) fuzz_require(i < vertices, "indices stay inside the vertices");
  fuzz_require(!m->mesh.indices.empty() && m->mesh.indices.size() % 3 == 0, "whole triangles");
  for (const auto& part : m->look.parts) {
    fuzz_require(std::size_t{part.first_index} + part.index_count <= m->mesh.indices.size(), "parts inside the indices");
    fuzz_require(part.material >= 0 && static_cast<std::size_t>(part.material) < m->look.materials.size(), "parts name materials");
  }
  for (const auto& t : m->look.textures)
    fuzz_require(t.rgba.size() == static_cast<std::size_t>(t.width) * static_cast<std::size_t>(t.height) * 4, "texture sizes");
  return 0;
}
