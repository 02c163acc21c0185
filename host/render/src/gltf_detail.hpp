#pragma once
// gltf.cpp's helpers for materials and textures (gltf_material.cpp), private to host/render.
#include <tiny_gltf.h>

#include <string>

#include "arkiosk/render/gltf.hpp"

namespace arkiosk::render::gltf_detail {

// Material `index` of the model; fails naming a texture that does not exist, a second
// texture-coordinate set or an unknown alpha mode.
Result<PbrMaterial> material_of(const tinygltf::Model& m, std::size_t index, const std::string& file);
// Texture `index` as 8-bit RGBA with its sampler's GL modes (unknown ones fall back to
// the spec's defaults); fails on an image that was not decoded.
Result<TextureImage> texture_of(const tinygltf::Model& m, std::size_t index, const std::string& file);

}  // namespace arkiosk::render::gltf_detail
