#pragma once
// glTF files with known geometry, written by the tests themselves: any mesh (a box of
// given size, a scene's table) under a two-node hierarchy (translation and rotation
// above, scale below), its buffer embedded as a data URI, so that what load_gltf makes
// of it can be compared with the ray cast of the same box (render_truth.hpp) or with the
// same mesh dropped on or against directly (tests/control/drop_test.cpp).
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "arkiosk/core/transform.hpp"
#include "arkiosk/render/mesh.hpp"

namespace arkiosk::render::test {

inline std::string base64(const std::vector<unsigned char>& bytes) {
  static const char* k = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  for (std::size_t i = 0; i < bytes.size(); i += 3) {
    const unsigned v = (bytes[i] << 16) | ((i + 1 < bytes.size() ? bytes[i + 1] : 0) << 8) |
                       (i + 2 < bytes.size() ? bytes[i + 2] : 0);
    out += k[(v >> 18) & 63];
    out += k[(v >> 12) & 63];
    out += i + 1 < bytes.size() ? k[(v >> 6) & 63] : '=';
    out += i + 2 < bytes.size() ? k[v & 63] : '=';
  }
  return out;
}

template <typename T>
void append(std::vector<unsigned char>& out, const std::vector<T>& values) {
  const auto* p = reinterpret_cast<const unsigned char*>(values.data());
  out.insert(out.end(), p, p + values.size() * sizeof(T));
}

// The glTF document of `mesh` under a two-node hierarchy: node 0 (T_model_parent) with
// child node 1 (scale `scale`) holding the mesh, whose vertices are stored carried back
// through both, so the model loads as `mesh` itself. 32-bit indices, texture
// coordinates `texcoords`, or at the unit square's corners (four vertices a face, as
// make_box's).
inline nlohmann::json gltf_of(const Mesh& mesh, const Transform& T_model_parent, const Vec3& scale,
                              const nlohmann::json& material, const std::vector<Eigen::Vector2f>* texcoords = nullptr,
                              std::vector<unsigned char>* glb_bin = nullptr) {
  std::vector<float> positions, normals, uv;
  const Transform inverse = T_model_parent.inverse();
  for (std::size_t i = 0; i < mesh.positions.size(); ++i) {
    const Vec3 p = (inverse * mesh.positions[i].cast<double>()).cwiseQuotient(scale);
    const Vec3 n = (inverse.linear() * mesh.normals[i].cast<double>()).cwiseProduct(scale).normalized();
    for (int k = 0; k < 3; ++k) {
      positions.push_back(static_cast<float>(p[k]));
      normals.push_back(static_cast<float>(n[k]));
    }
    const float corners[4][2] = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
    uv.push_back(texcoords ? (*texcoords)[i].x() : corners[i % 4][0]);
    uv.push_back(texcoords ? (*texcoords)[i].y() : corners[i % 4][1]);
  }
  std::vector<unsigned char> bytes;
  append(bytes, positions);
  append(bytes, normals);
  append(bytes, uv);
  append(bytes, mesh.indices);
  const std::size_t n = mesh.positions.size();
  const Quat q(T_model_parent.linear());
  const Vec3 t = T_model_parent.translation();
  using nlohmann::json;
  json materials = json::array();  // not json::array({material}): {} would become []
  materials.push_back(material.is_null() ? json::object() : material);
  json doc = {
      {"asset", {{"version", "2.0"}, {"generator", "arkiosk tests"}}},
      {"scene", 0},
      {"scenes", json::array({{{"nodes", {0}}}})},
      {"nodes", json::array({{{"translation", {t.x(), t.y(), t.z()}}, {"rotation", {q.x(), q.y(), q.z(), q.w()}}, {"children", {1}}},
                             {{"scale", {scale.x(), scale.y(), scale.z()}}, {"mesh", 0}}})},
      {"meshes", json::array({{{"primitives", json::array({{{"attributes", {{"POSITION", 0}, {"NORMAL", 1}, {"TEXCOORD_0", 2}}},
                                                             {"indices", 3}, {"material", 0}}})}}})},
      {"materials", materials},
      {"buffers", json::array({glb_bin ? json{{"byteLength", bytes.size()}}
                                       : json{{"byteLength", bytes.size()}, {"uri", "data:application/octet-stream;base64," + base64(bytes)}}})},
      {"bufferViews", json::array({{{"buffer", 0}, {"byteOffset", 0}, {"byteLength", n * 12}},
                                   {{"buffer", 0}, {"byteOffset", n * 12}, {"byteLength", n * 12}},
                                   {{"buffer", 0}, {"byteOffset", n * 24}, {"byteLength", n * 8}},
                                   {{"buffer", 0}, {"byteOffset", n * 32}, {"byteLength", mesh.indices.size() * 4}}})},
      {"accessors", json::array({{{"bufferView", 0}, {"componentType", 5126}, {"count", n}, {"type", "VEC3"}},
                                 {{"bufferView", 1}, {"componentType", 5126}, {"count", n}, {"type", "VEC3"}},
                                 {{"bufferView", 2}, {"componentType", 5126}, {"count", n}, {"type", "VEC2"}},
                                 {{"bufferView", 3}, {"componentType", 5125}, {"count", mesh.indices.size()}, {"type", "SCALAR"}}})}};
  if (glb_bin) *glb_bin = std::move(bytes);
  return doc;
}

struct GltfBox {
  Vec3 size = Vec3::Ones();
  Transform T_model_parent = Transform::Identity();  // the root node's translation and rotation
  nlohmann::json material = nlohmann::json::object();
};

// A box of `size` whose frame in the model is T_model_parent: make_box(1, 1, 1) stored
// with the child node's scale = size.
inline nlohmann::json gltf_box(const GltfBox& box) {
  Mesh m = make_box(Vec3::Ones());
  for (auto& p : m.positions) p = (box.T_model_parent * p.cast<double>().cwiseProduct(box.size)).cast<float>();
  for (auto& n : m.normals) n = (box.T_model_parent.linear() * n.cast<double>().cwiseQuotient(box.size)).normalized().cast<float>();
  return gltf_of(m, box.T_model_parent, box.size, box.material);
}

// A .glb of `doc` with `bin` as its binary chunk (gltf_of's glb_bin).
inline std::filesystem::path write_glb(const std::filesystem::path& path, const nlohmann::json& doc,
                                       std::vector<unsigned char> bin) {
  std::string text = doc.dump();
  text.append((4 - text.size() % 4) % 4, ' ');
  bin.resize((bin.size() + 3) / 4 * 4, 0);
  const auto u32 = [](std::string& out, std::uint32_t v) { out.append(reinterpret_cast<const char*>(&v), 4); };
  std::string out = "glTF";
  u32(out, 2);
  u32(out, static_cast<std::uint32_t>(12 + 8 + text.size() + 8 + bin.size()));
  u32(out, static_cast<std::uint32_t>(text.size()));
  out += "JSON" + text;
  u32(out, static_cast<std::uint32_t>(bin.size()));
  out.append("BIN\0", 4);
  out.append(reinterpret_cast<const char*>(bin.data()), bin.size());
  std::filesystem::create_directories(path.parent_path());
  std::ofstream(path, std::ios::binary) << out;
  return path;
}

inline std::filesystem::path write_gltf(const std::filesystem::path& path, const nlohmann::json& doc) {
  std::filesystem::create_directories(path.parent_path());
  std::ofstream(path) << doc.dump();
  return path;
}

}  // namespace arkiosk::render::test
