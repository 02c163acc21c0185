// glTF materials and textures (gltf.cpp reads the geometry).
#include <tiny_gltf.h>

#include <algorithm>
#include <cmath>
#include <cstring>

#include "gltf_detail.hpp"

namespace arkiosk::render::gltf_detail {
namespace {

Status texture_ref(const tinygltf::Model& m, int index, int texcoord, const tinygltf::ExtensionMap& ext,
                   const std::string& what, int& out) {
  if (index < 0) return {};
  if (static_cast<std::size_t>(index) >= m.textures.size()) return fail(Errc::parse, what + " names a texture that does not exist");
  // A second UV set would need a second attribute stream through every pass.
  if (texcoord != 0) {
    return fail(Errc::parse, what + " reads texture coordinate set " + std::to_string(texcoord) +
                                 " (TEXCOORD_" + std::to_string(texcoord) + "); arkiosk supports TEXCOORD_0 only");
  }
  (void)ext;  // KHR_texture_transform, when only used, is left out (noted by check_features)
  out = index;
  return {};
}

float clamp01(double v) { return static_cast<float>(std::clamp(std::isfinite(v) ? v : 0.0, 0.0, 1.0)); }

}  // namespace

Result<PbrMaterial> material_of(const tinygltf::Model& m, std::size_t index, const std::string& file) {
  const tinygltf::Material& g = m.materials[index];
  const std::string what = file + ": material " + std::to_string(index) + (g.name.empty() ? "" : " '" + g.name + "'");
  PbrMaterial p;
  p.name = g.name;
  const auto& pbr = g.pbrMetallicRoughness;
  if (pbr.baseColorFactor.size() == 4)
    for (int i = 0; i < 4; ++i) p.base_colour[i] = clamp01(pbr.baseColorFactor[static_cast<std::size_t>(i)]);
  p.metallic = clamp01(pbr.metallicFactor);
  p.roughness = clamp01(pbr.roughnessFactor);
  float strength = 1.0f;
  if (auto it = g.extensions.find("KHR_materials_emissive_strength"); it != g.extensions.end() && it->second.Has("emissiveStrength")) {
    const double s = it->second.Get("emissiveStrength").GetNumberAsDouble();
    if (std::isfinite(s) && s >= 0) strength = static_cast<float>(s);
  }
  if (g.emissiveFactor.size() == 3)
    for (int i = 0; i < 3; ++i) p.emissive[i] = clamp01(g.emissiveFactor[static_cast<std::size_t>(i)]) * strength;
  struct Ref { int index, texcoord; const tinygltf::ExtensionMap* ext; const char* name; int* out; };
  for (const Ref& r : {Ref{pbr.baseColorTexture.index, pbr.baseColorTexture.texCoord, &pbr.baseColorTexture.extensions, "baseColorTexture", &p.base_colour_texture},
                       Ref{pbr.metallicRoughnessTexture.index, pbr.metallicRoughnessTexture.texCoord, &pbr.metallicRoughnessTexture.extensions, "metallicRoughnessTexture", &p.metallic_roughness_texture},
                       Ref{g.normalTexture.index, g.normalTexture.texCoord, &g.normalTexture.extensions, "normalTexture", &p.normal_texture},
                       Ref{g.occlusionTexture.index, g.occlusionTexture.texCoord, &g.occlusionTexture.extensions, "occlusionTexture", &p.occlusion_texture},
                       Ref{g.emissiveTexture.index, g.emissiveTexture.texCoord, &g.emissiveTexture.extensions, "emissiveTexture", &p.emissive_texture}}) {
    if (auto ok = texture_ref(m, r.index, r.texcoord, *r.ext, what + " " + r.name, *r.out); !ok) return tl::unexpected(ok.error());
  }
  p.normal_scale = std::isfinite(g.normalTexture.scale) ? static_cast<float>(g.normalTexture.scale) : 1.0f;
  p.occlusion_strength = clamp01(g.occlusionTexture.strength);
  if (g.alphaMode == "MASK") p.alpha_mode = AlphaMode::mask;
  else if (g.alphaMode == "BLEND") p.alpha_mode = AlphaMode::blend;
  else if (!g.alphaMode.empty() && g.alphaMode != "OPAQUE") return fail(Errc::parse, what + ": alphaMode '" + g.alphaMode + "' is not OPAQUE, MASK or BLEND");
  p.alpha_cutoff = std::isfinite(g.alphaCutoff) ? static_cast<float>(std::max(g.alphaCutoff, 0.0)) : 0.5f;
  p.double_sided = g.doubleSided;
  return p;
}

// The texture's image as 8-bit RGBA with its sampler's modes. tinygltf decodes to RGBA
// already (it asks stb for four channels); 16-bit images keep their high bytes.
Result<TextureImage> texture_of(const tinygltf::Model& m, std::size_t index, const std::string& file) {
  const tinygltf::Texture& t = m.textures[index];
  const std::string what = file + ": texture " + std::to_string(index);
  if (t.source < 0 || static_cast<std::size_t>(t.source) >= m.images.size()) {
    return fail(Errc::parse, what + " has no image (its extensions may name one arkiosk cannot decode)");
  }
  const tinygltf::Image& img = m.images[static_cast<std::size_t>(t.source)];
  const std::string image = what + " image " + std::to_string(t.source) + (img.uri.empty() ? "" : " '" + img.uri + "'");
  const int bytes = img.bits == 16 ? 2 : 1;
  if (img.width <= 0 || img.height <= 0 || img.component < 1 || img.component > 4 || (img.bits != 8 && img.bits != 16) ||
      img.image.size() != static_cast<std::size_t>(img.width) * static_cast<std::size_t>(img.height) *
                              static_cast<std::size_t>(img.component) * static_cast<std::size_t>(bytes)) {
    return fail(Errc::parse, image + " was not decoded (missing file or unknown format)");
  }
  TextureImage out;
  out.width = img.width;
  out.height = img.height;
  const std::size_t pixels = static_cast<std::size_t>(img.width) * static_cast<std::size_t>(img.height);
  out.rgba.resize(pixels * 4);
  const auto c = static_cast<std::size_t>(img.component);
  for (std::size_t i = 0; i < pixels; ++i) {
    auto at = [&](std::size_t k) { return img.image[(i * c + k) * static_cast<std::size_t>(bytes) + static_cast<std::size_t>(bytes - 1)]; };
    const std::uint8_t grey = at(0);
    out.rgba[4 * i + 0] = grey;
    out.rgba[4 * i + 1] = c >= 3 ? at(1) : grey;
    out.rgba[4 * i + 2] = c >= 3 ? at(2) : grey;
    out.rgba[4 * i + 3] = c == 4 ? at(3) : (c == 2 ? at(1) : 255);
  }
  if (t.sampler >= 0 && static_cast<std::size_t>(t.sampler) < m.samplers.size()) {
    const tinygltf::Sampler& s = m.samplers[static_cast<std::size_t>(t.sampler)];
    // The schema lists the values; a file outside it keeps the defaults rather than
    // handing GL an enum it rejects.
    const auto one_of = [](int v, std::initializer_list<int> ok) { return std::find(ok.begin(), ok.end(), v) != ok.end(); };
    const std::initializer_list<int> wraps = {0x812F, 0x8370, 0x2901};  // CLAMP_TO_EDGE, MIRRORED_REPEAT, REPEAT
    if (one_of(s.wrapS, wraps)) out.wrap_s = s.wrapS;
    if (one_of(s.wrapT, wraps)) out.wrap_t = s.wrapT;
    if (one_of(s.minFilter, {0x2600, 0x2601, 0x2700, 0x2701, 0x2702, 0x2703})) out.min_filter = s.minFilter;
    if (one_of(s.magFilter, {0x2600, 0x2601})) out.mag_filter = s.magFilter;
  }
  return out;
}

}  // namespace arkiosk::render::gltf_detail
