#pragma once
// glTF 2.0 models (.gltf and .glb, read by tinygltf): the content people bring, with
// metallic-roughness PBR materials and their textures. The geometry comes out as an
// ordinary Mesh (node transforms applied, metres, counter-clockwise outside), so
// occlusion, collision and gravity treat it as they treat an OBJ; the look (texture
// coordinates, vertex colours, materials, images) rides beside it for the renderer.
//
// What arkiosk does not draw is refused naming the feature: Draco or meshopt compression
// and any other required extension it lacks, skins, morph targets, sparse accessors, a
// second texture-coordinate set. What it can leave out without changing the shape is
// noted instead (animations, cameras, optional extensions, points and lines).
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "arkiosk/core/error.hpp"
#include "arkiosk/render/mesh.hpp"

namespace arkiosk::render {

// An image ready for GL: RGBA, 8 bits a channel, row 0 first as the file stores it
// (glTF's texture coordinates put (0, 0) at the image's first row).
struct TextureImage {
  int width = 0, height = 0;
  std::vector<std::uint8_t> rgba;
  // The glTF sampler's GL enums (GL_REPEAT, GL_LINEAR_MIPMAP_LINEAR, ...).
  int wrap_s = 0x2901, wrap_t = 0x2901;          // GL_REPEAT
  int min_filter = 0x2703, mag_filter = 0x2601;  // GL_LINEAR_MIPMAP_LINEAR, GL_LINEAR
};

enum class AlphaMode { opaque, mask, blend };

// glTF's material, metallic-roughness. A texture index is into PbrLook::textures, -1
// for none. Colours are linear; base colour and emissive images are sRGB (the GPU
// decodes them), the others linear, as the spec says.
struct PbrMaterial {
  std::string name;
  Eigen::Vector4f base_colour = Eigen::Vector4f::Ones();
  float metallic = 1.0f, roughness = 1.0f;
  Eigen::Vector3f emissive = Eigen::Vector3f::Zero();  // emissiveFactor x KHR_materials_emissive_strength
  int base_colour_texture = -1, metallic_roughness_texture = -1, normal_texture = -1, occlusion_texture = -1,
      emissive_texture = -1;
  float normal_scale = 1.0f, occlusion_strength = 1.0f;
  AlphaMode alpha_mode = AlphaMode::opaque;
  float alpha_cutoff = 0.5f;
  bool double_sided = false;
};

// A run of the mesh's triangles drawn with one material.
struct PbrPart {
  std::uint32_t first_index = 0, index_count = 0;  // into Mesh::indices
  int material = 0;                                // into PbrLook::materials
};

// How a mesh looks under PBR: per-vertex attributes parallel to Mesh::positions.
struct PbrLook {
  std::vector<Eigen::Vector2f> uv;       // TEXCOORD_0; (0, 0) where the file has none
  std::vector<Eigen::Vector4f> colours;  // COLOR_0, linear RGBA; white where the file has none
  std::vector<PbrPart> parts;
  std::vector<PbrMaterial> materials;
  std::vector<TextureImage> textures;
  bool empty() const { return parts.empty(); }
};

struct GltfModel {
  Mesh mesh;
  PbrLook look;
  std::vector<std::string> notes;  // what was left out, for the log ("animations: shown at rest")
};

// Loads a .gltf (with its .bin and images beside it, or embedded) or a .glb. Fails
// naming the file and what is wrong: a missing or unreadable file, a schema error, an
// accessor or index out of range, a value that is not finite, a zero normal, a node that
// is its own ancestor, a feature arkiosk does not support, or no triangles at all.
Result<GltfModel> load_gltf(const std::filesystem::path& path);
// The same from a file's bytes (.glb when they start with its magic): `source` names it
// in messages, and its .bin and images resolve against `base_dir`.
Result<GltfModel> parse_gltf(std::string_view bytes, std::string_view source, const std::filesystem::path& base_dir);

}  // namespace arkiosk::render
