// glTF 2.0 through tinygltf (Debian's build decodes the images with stb_image). tinygltf
// checks the JSON against the schema; everything it leaves to the reader (that offsets
// and indices stay inside their buffers, that values are finite, that the node graph is
// a forest, that URIs stay beside the model) is checked here before a byte is used.
#include "arkiosk/render/gltf.hpp"

#include <tiny_gltf.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <set>

#include <nlohmann/json.hpp>

#include "arkiosk/core/file.hpp"

#include "gltf_detail.hpp"

namespace arkiosk::render {
namespace {

using Model = tinygltf::Model;

// The extensions arkiosk reads (KHR_mesh_quantization: the integer attributes below):
// a file may require these; any other it requires is refused, and one it only uses is
// left out with a note.
constexpr int kMaxNodeDepth = 256;  // the walk recurses once a level
constexpr int kMaxJsonDepth = 64;   // tinygltf's JSON reader recurses too

const std::set<std::string> kSupported = {"KHR_materials_emissive_strength", "KHR_mesh_quantization"};

struct Loader {
  const Model& model;
  std::string file;
  GltfModel out;
  std::set<int> ancestors;  // the node path being walked: a node met again is a cycle
  std::set<int> visited;    // every node walked so far

  tl::unexpected<Error> fail_with(const std::string& what) const { return fail(Errc::parse, file + ": " + what); }
};

Status check_features(Loader& l) {
  const Model& m = l.model;
  for (const std::string& ext : m.extensionsRequired) {
    if (!kSupported.count(ext)) {
      return l.fail_with("requires the extension " + ext + ", which arkiosk does not support");
    }
  }
  for (const std::string& ext : m.extensionsUsed) {
    if (!kSupported.count(ext)) l.out.notes.push_back("extension " + ext + " not used: drawn without it");
  }
  if (!m.skins.empty()) return l.fail_with("uses skinning (" + std::to_string(m.skins.size()) + " skins), which arkiosk does not support");
  if (!m.animations.empty()) l.out.notes.push_back("animations not played: the model is shown at rest");
  if (!m.cameras.empty()) l.out.notes.push_back("cameras ignored: the kiosk's camera is the real one");
  return {};
}

// The element at `i` of an accessor as floats (normalized integers scaled as the spec
// says, other integers as they are), after the bounds were checked by `view_of`.
float component(const unsigned char* p, int type, bool normalized) {
  auto scaled = [&](auto v, double max) { return normalized ? std::max(static_cast<float>(v / max), -1.0f) : static_cast<float>(v); };
  switch (type) {
    case TINYGLTF_COMPONENT_TYPE_FLOAT: { float f; std::memcpy(&f, p, 4); return f; }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: return scaled(*p, 255.0);
    case TINYGLTF_COMPONENT_TYPE_BYTE: return scaled(static_cast<std::int8_t>(*p), 127.0);
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: { std::uint16_t v; std::memcpy(&v, p, 2); return scaled(v, 65535.0); }
    case TINYGLTF_COMPONENT_TYPE_SHORT: { std::int16_t v; std::memcpy(&v, p, 2); return scaled(v, 32767.0); }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: { std::uint32_t v; std::memcpy(&v, p, 4); return static_cast<float>(v); }
    default: return std::nanf("");
  }
}

struct View {
  const unsigned char* data = nullptr;
  std::size_t count = 0, stride = 0;
  int components = 0, type = 0;
  bool normalized = false;
  float at(std::size_t i, int c) const {
    return component(data + i * stride + static_cast<std::size_t>(c) * static_cast<std::size_t>(tinygltf::GetComponentSizeInBytes(static_cast<std::uint32_t>(type))), type, normalized);
  }
};

// Accessor `index`'s bytes, checked to lie inside its buffer view and buffer.
Result<View> view_of(const Loader& l, int index, const std::string& what) {
  const Model& m = l.model;
  const std::string name = what + " (accessor " + std::to_string(index) + ")";
  if (index < 0 || static_cast<std::size_t>(index) >= m.accessors.size()) return l.fail_with(name + " does not exist");
  const tinygltf::Accessor& a = m.accessors[static_cast<std::size_t>(index)];
  if (a.sparse.isSparse) return l.fail_with(name + " is a sparse accessor, which arkiosk does not support");
  if (a.bufferView < 0 || static_cast<std::size_t>(a.bufferView) >= m.bufferViews.size()) {
    return l.fail_with(name + " has no buffer view");
  }
  const tinygltf::BufferView& bv = m.bufferViews[static_cast<std::size_t>(a.bufferView)];
  if (bv.buffer < 0 || static_cast<std::size_t>(bv.buffer) >= m.buffers.size()) return l.fail_with(name + ": its buffer does not exist");
  const std::size_t buffer_size = m.buffers[static_cast<std::size_t>(bv.buffer)].data.size();
  const int size = tinygltf::GetComponentSizeInBytes(static_cast<std::uint32_t>(a.componentType));
  const int components = tinygltf::GetNumComponentsInType(static_cast<std::uint32_t>(a.type));
  const int stride = a.ByteStride(bv);
  if (size <= 0 || components <= 0 || stride <= 0) return l.fail_with(name + " has an invalid type or stride");
  const std::size_t element = static_cast<std::size_t>(size) * static_cast<std::size_t>(components);
  const std::size_t count = a.count;
  // Every sum and product below stays under the buffer's size, so none can wrap (the
  // file gives 64-bit offsets and counts).
  const auto past_end = [&] {
    return l.fail_with(name + " reaches past the end of its buffer (" + std::to_string(buffer_size) + " bytes)");
  };
  if (bv.byteOffset > buffer_size || bv.byteLength > buffer_size - bv.byteOffset || a.byteOffset > bv.byteLength) {
    return past_end();
  }
  const std::size_t available = bv.byteLength - a.byteOffset;
  if (count > 0 && (element > available || count - 1 > (available - element) / static_cast<std::size_t>(stride))) {
    return past_end();
  }
  const std::size_t start = bv.byteOffset + a.byteOffset;
  return View{m.buffers[static_cast<std::size_t>(bv.buffer)].data.data() + start, count,
              static_cast<std::size_t>(stride), components, a.componentType, a.normalized};
}

// An attribute as `width`-wide float vectors, every value finite.
Result<std::vector<float>> read_attribute(const Loader& l, int index, std::initializer_list<int> widths,
                                          const std::string& what) {
  auto v = view_of(l, index, what);
  if (!v) return tl::unexpected(v.error());
  if (std::find(widths.begin(), widths.end(), v->components) == widths.end()) {
    return l.fail_with(what + " (accessor " + std::to_string(index) + ") has " + std::to_string(v->components) + " components");
  }
  std::vector<float> out(v->count * static_cast<std::size_t>(v->components));
  for (std::size_t i = 0; i < v->count; ++i)
    for (int c = 0; c < v->components; ++c) {
      const float f = v->at(i, c);
      if (!std::isfinite(f)) return l.fail_with(what + " (accessor " + std::to_string(index) + ") holds a value that is not finite");
      out[i * static_cast<std::size_t>(v->components) + static_cast<std::size_t>(c)] = f;
    }
  return out;
}

Result<std::vector<std::uint32_t>> read_indices(const Loader& l, const tinygltf::Primitive& p, std::size_t vertices,
                                                const std::string& what) {
  std::vector<std::uint32_t> out;
  if (p.indices < 0) {
    out.resize(vertices);
    for (std::size_t i = 0; i < vertices; ++i) out[i] = static_cast<std::uint32_t>(i);
    return out;
  }
  auto v = view_of(l, p.indices, what + " indices");
  if (!v) return tl::unexpected(v.error());
  if (v->components != 1 || (v->type != TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE &&
                             v->type != TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT &&
                             v->type != TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT)) {
    return l.fail_with(what + " indices must be unsigned integer scalars");
  }
  out.resize(v->count);
  for (std::size_t i = 0; i < v->count; ++i) {
    // As integers: a float holds them exactly only up to 2^24.
    const unsigned char* p8 = v->data + i * v->stride;
    std::uint32_t index = 0;
    if (v->type == TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE) index = *p8;
    else if (v->type == TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT) { std::uint16_t s16; std::memcpy(&s16, p8, 2); index = s16; }
    else std::memcpy(&index, p8, 4);
    if (index >= vertices) {
      return l.fail_with(what + " has an index out of range (" + std::to_string(index) + ", with " +
                         std::to_string(vertices) + " vertices)");
    }
    out[i] = index;
  }
  return out;
}

// Triangle lists from the three triangle modes, counter-clockwise as the spec orders them.
std::vector<std::uint32_t> triangles_of(int mode, const std::vector<std::uint32_t>& v) {
  std::vector<std::uint32_t> t;
  if (mode == TINYGLTF_MODE_TRIANGLES) {
    t.assign(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 3 * 3));
  } else if (mode == TINYGLTF_MODE_TRIANGLE_STRIP) {
    for (std::size_t i = 0; i + 2 < v.size(); ++i) {
      const bool odd = i % 2 == 1;
      for (std::uint32_t k : {v[i], v[i + (odd ? 2 : 1)], v[i + (odd ? 1 : 2)]}) t.push_back(k);
    }
  } else if (mode == TINYGLTF_MODE_TRIANGLE_FAN) {
    for (std::size_t i = 1; i + 1 < v.size(); ++i)
      for (std::uint32_t k : {v[i], v[i + 1], v[0]}) t.push_back(k);
  }
  return t;
}

const char* mode_name(int mode) {
  switch (mode) {
    case TINYGLTF_MODE_POINTS: return "points";
    case TINYGLTF_MODE_LINE: return "lines";
    case TINYGLTF_MODE_LINE_LOOP: return "line loops";
    case TINYGLTF_MODE_LINE_STRIP: return "line strips";
    default: return "primitives of an unknown mode";
  }
}

Eigen::Matrix4d local_transform(const tinygltf::Node& n) {
  Eigen::Matrix4d M = Eigen::Matrix4d::Identity();
  if (n.matrix.size() == 16) {
    for (int i = 0; i < 16; ++i) M(i % 4, i / 4) = n.matrix[static_cast<std::size_t>(i)];  // column-major
    return M;
  }
  Eigen::Affine3d T = Eigen::Affine3d::Identity();
  if (n.translation.size() == 3) T.translate(Eigen::Vector3d(n.translation[0], n.translation[1], n.translation[2]));
  if (n.rotation.size() == 4) {
    const Eigen::Quaterniond q(n.rotation[3], n.rotation[0], n.rotation[1], n.rotation[2]);  // glTF: x, y, z, w
    if (q.norm() > 0) T.rotate(q.normalized());
  }
  if (n.scale.size() == 3) T.scale(Eigen::Vector3d(n.scale[0], n.scale[1], n.scale[2]));
  return T.matrix();
}

struct Attributes {
  std::vector<float> positions, normals, uv, colours;
  int colour_width = 4;
};

Result<Attributes> attributes_of(const Loader& l, const tinygltf::Primitive& p, const std::string& what) {
  Attributes a;
  const auto find = [&](const char* key) { auto it = p.attributes.find(key); return it == p.attributes.end() ? -1 : it->second; };
  if (find("POSITION") < 0) return l.fail_with(what + " has no POSITION");
  auto positions = read_attribute(l, find("POSITION"), {3}, what + " POSITION");
  if (!positions) return tl::unexpected(positions.error());
  a.positions = std::move(*positions);
  const std::size_t n = a.positions.size() / 3;
  struct Optional { const char* key; std::initializer_list<int> widths; std::vector<float>* into; };
  for (const Optional& o : {Optional{"NORMAL", {3}, &a.normals}, Optional{"TEXCOORD_0", {2}, &a.uv},
                            Optional{"COLOR_0", {3, 4}, &a.colours}}) {
    if (find(o.key) < 0) continue;
    auto v = read_attribute(l, find(o.key), o.widths, what + " " + o.key);
    if (!v) return tl::unexpected(v.error());
    const auto& accessor = l.model.accessors[static_cast<std::size_t>(find(o.key))];  // read_attribute checked it exists
    if (accessor.count != n) return l.fail_with(what + " " + o.key + " has a count that differs from POSITION's");
    const std::size_t width = v->size() / std::max<std::size_t>(n, 1);
    if (o.into == &a.colours) a.colour_width = static_cast<int>(width);
    *o.into = std::move(*v);
  }
  for (std::size_t i = 0; i < a.normals.size() / 3; ++i) {
    const Eigen::Vector3f v(a.normals[3 * i], a.normals[3 * i + 1], a.normals[3 * i + 2]);
    if (std::abs(v.norm() - 1.0f) > 0.1f) {
      return l.fail_with(what + " NORMAL " + std::to_string(i) + " is not of unit length (" + std::to_string(v.norm()) + ")");
    }
  }
  return a;
}

// Appends one primitive, its positions and normals carried into the model's frame by M.
Status add_primitive(Loader& l, const tinygltf::Primitive& p, const Eigen::Matrix4d& M, const std::string& what) {
  const int mode = p.mode < 0 ? TINYGLTF_MODE_TRIANGLES : p.mode;
  if (mode != TINYGLTF_MODE_TRIANGLES && mode != TINYGLTF_MODE_TRIANGLE_STRIP && mode != TINYGLTF_MODE_TRIANGLE_FAN) {
    l.out.notes.push_back(what + ": " + mode_name(mode) + " not drawn (arkiosk draws triangles)");
    return {};
  }
  if (p.extensions.count("KHR_draco_mesh_compression")) {
    return l.fail_with(what + " is compressed with KHR_draco_mesh_compression, which arkiosk does not support");
  }
  if (!p.targets.empty()) return l.fail_with(what + " has morph targets, which arkiosk does not support");
  if (p.material >= static_cast<int>(l.model.materials.size())) return l.fail_with(what + " names a material that does not exist");
  auto a = attributes_of(l, p, what);
  if (!a) return tl::unexpected(a.error());
  const std::size_t n = a->positions.size() / 3;
  auto indices = read_indices(l, p, n, what);
  if (!indices) return tl::unexpected(indices.error());
  std::vector<std::uint32_t> tri = triangles_of(mode, *indices);
  if (tri.empty()) return {};
  Mesh& mesh = l.out.mesh;
  PbrLook& look = l.out.look;
  const Eigen::Matrix3d R = M.topLeftCorner<3, 3>();
  if (!(std::abs(R.determinant()) > 1e-30)) return {};  // a zero scale hides the node (glTF's way)
  const Eigen::Matrix3d N = R.inverse().transpose();
  const bool mirrored = R.determinant() < 0;
  // Without normals the spec asks for flat shading: every triangle gets its own vertices.
  const bool flat = a->normals.empty();
  const auto base = static_cast<std::uint32_t>(mesh.positions.size());
  const auto first = static_cast<std::uint32_t>(mesh.indices.size());
  bool finite = true;  // in float, after the node's transform (a huge scale overflows)
  const auto add_vertex = [&](std::uint32_t v) {
    const Eigen::Vector3d p3(a->positions[3 * v], a->positions[3 * v + 1], a->positions[3 * v + 2]);
    mesh.positions.push_back((R * p3 + M.topRightCorner<3, 1>()).cast<float>());
    finite = finite && mesh.positions.back().allFinite();
    if (!flat) {
      mesh.normals.push_back((N * Eigen::Vector3d(a->normals[3 * v], a->normals[3 * v + 1], a->normals[3 * v + 2])).normalized().cast<float>());
      finite = finite && mesh.normals.back().allFinite();
    }
    look.uv.push_back(a->uv.empty() ? Eigen::Vector2f::Zero() : Eigen::Vector2f(a->uv[2 * v], a->uv[2 * v + 1]));
    const std::size_t w = static_cast<std::size_t>(a->colour_width);
    look.colours.push_back(a->colours.empty() ? Eigen::Vector4f::Ones()
                                              : Eigen::Vector4f(a->colours[w * v], a->colours[w * v + 1], a->colours[w * v + 2], w == 4 ? a->colours[w * v + 3] : 1.0f));
  };
  if (flat) {
    for (std::size_t t = 0; t + 2 < tri.size(); t += 3) {
      for (int k = 0; k < 3; ++k) add_vertex(tri[t + static_cast<std::size_t>(mirrored ? 2 - k : k)]);
      const std::size_t v0 = mesh.positions.size() - 3;
      Eigen::Vector3f nrm = (mesh.positions[v0 + 1] - mesh.positions[v0]).cross(mesh.positions[v0 + 2] - mesh.positions[v0]);
      nrm = nrm.norm() > 0 ? nrm.normalized() : Eigen::Vector3f::UnitZ();
      for (int k = 0; k < 3; ++k) mesh.normals.push_back(nrm);
      for (int k = 0; k < 3; ++k) mesh.indices.push_back(static_cast<std::uint32_t>(v0) + static_cast<std::uint32_t>(k));
    }
  } else {
    for (std::size_t v = 0; v < n; ++v) add_vertex(static_cast<std::uint32_t>(v));
    for (std::size_t t = 0; t + 2 < tri.size(); t += 3)
      for (int k = 0; k < 3; ++k) mesh.indices.push_back(base + tri[t + static_cast<std::size_t>(mirrored ? 2 - k : k)]);
  }
  if (!finite) return l.fail_with(what + ": its node's transform takes a vertex or normal past what a float holds");
  look.parts.push_back({first, static_cast<std::uint32_t>(mesh.indices.size()) - first, std::max(p.material, 0)});
  return {};
}

Status walk(Loader& l, int node, const Eigen::Matrix4d& parent, int depth = 0) {
  const Model& m = l.model;
  if (node < 0 || static_cast<std::size_t>(node) >= m.nodes.size()) return l.fail_with("node " + std::to_string(node) + " does not exist");
  if (l.ancestors.count(node)) return l.fail_with("node " + std::to_string(node) + " is its own ancestor (recursive nodes)");
  // The spec's node graph is a forest: a node met twice has two parents (and a file
  // could otherwise ask for 2^n copies of a mesh).
  if (!l.visited.insert(node).second) return l.fail_with("node " + std::to_string(node) + " has more than one parent");
  if (depth > kMaxNodeDepth) return l.fail_with("nodes nest deeper than " + std::to_string(kMaxNodeDepth));
  l.ancestors.insert(node);
  const tinygltf::Node& n = m.nodes[static_cast<std::size_t>(node)];
  const Eigen::Matrix4d M = parent * local_transform(n);
  if (!M.allFinite()) return l.fail_with("node " + std::to_string(node) + " has a transform that is not finite");
  if (n.mesh >= 0) {
    if (static_cast<std::size_t>(n.mesh) >= m.meshes.size()) return l.fail_with("node " + std::to_string(node) + " names a mesh that does not exist");
    const tinygltf::Mesh& mesh = m.meshes[static_cast<std::size_t>(n.mesh)];
    for (std::size_t i = 0; i < mesh.primitives.size(); ++i) {
      const std::string what = "mesh " + std::to_string(n.mesh) + " primitive " + std::to_string(i);
      if (auto ok = add_primitive(l, mesh.primitives[i], M, what); !ok) return ok;
    }
  }
  for (int child : n.children)
    if (auto ok = walk(l, child, M, depth + 1); !ok) return ok;
  l.ancestors.erase(node);
  return {};
}

// The nodes to draw: the default scene's roots, or (no scene) every node no other names
// as a child.
std::vector<int> roots_of(const Model& m) {
  if (!m.scenes.empty()) {
    const std::size_t s = m.defaultScene >= 0 && static_cast<std::size_t>(m.defaultScene) < m.scenes.size()
                              ? static_cast<std::size_t>(m.defaultScene) : 0;
    return m.scenes[s].nodes;
  }
  std::vector<bool> child(m.nodes.size(), false);
  for (const tinygltf::Node& n : m.nodes)
    for (int c : n.children)
      if (c >= 0 && static_cast<std::size_t>(c) < child.size()) child[static_cast<std::size_t>(c)] = true;
  std::vector<int> roots;
  for (std::size_t i = 0; i < child.size(); ++i)
    if (!child[i]) roots.push_back(static_cast<int>(i));
  return roots;
}

// The JSON that tinygltf will read: the whole text, or a .glb's first chunk.
Result<std::string_view> json_of(std::string_view bytes, const std::string& file) {
  if (bytes.substr(0, 4) != "glTF") return bytes;
  std::uint32_t version = 0, json_length = 0;
  if (bytes.size() >= 20) {
    std::memcpy(&version, bytes.data() + 4, 4);
    std::memcpy(&json_length, bytes.data() + 12, 4);
  }
  if (version != 2) {
    return fail(Errc::version, file + ": a glTF " + std::to_string(version) + " binary; arkiosk reads glTF 2.x");
  }
  if (bytes.substr(16, 4) != "JSON" || json_length > bytes.size() - 20) return fail(Errc::parse, file + ": a .glb without its JSON chunk");
  return bytes.substr(20, json_length);
}

// What tinygltf accepts without complaint but cannot be drawn, said before it reads the
// buffers: the version, required extensions (Draco's accessors have no buffer view, so
// tinygltf's own error would not name the extension), primitives that are not a list.
// What tinygltf would read unchecked: buffers, the buffer views images are decoded
// from, and the files URIs name (only beside the model: no absolute path, no "..", no
// other scheme than data:).
Status check_buffers_and_uris(const nlohmann::json& doc, const std::string& file) {
  const auto list = [&](const char* key) { const auto it = doc.find(key); return it != doc.end() && it->is_array() ? *it : nlohmann::json::array(); };
  const nlohmann::json buffers = list("buffers"), views = list("bufferViews");
  const auto number = [](const nlohmann::json& j, const char* key) -> std::uint64_t {
    return j.contains(key) && j[key].is_number_unsigned() ? j[key].get<std::uint64_t>() : 0;
  };
  for (std::size_t i = 0; i < buffers.size(); ++i)
    if (!buffers[i].is_object() || number(buffers[i], "byteLength") < 1) {
      return fail(Errc::parse, file + ": buffer " + std::to_string(i) + " has no byteLength of at least 1 (schema)");
    }
  for (const char* key : {"buffers", "images"})
    for (const auto& entry : list(key)) {
      if (!entry.is_object() || !entry.contains("uri") || !entry["uri"].is_string()) continue;
      const std::string uri = entry["uri"].get<std::string>();
      if (uri.rfind("data:", 0) == 0) continue;
      if (uri.empty() || uri[0] == '/' || uri.find("..") != std::string::npos || uri.find("://") != std::string::npos) {
        return fail(Errc::parse, file + ": the URI '" + uri + "' is not a file beside the model");
      }
    }
  for (const auto& image : list("images")) {
    if (!image.is_object() || !image.contains("bufferView")) continue;
    const std::uint64_t v = number(image, "bufferView");
    if (!image["bufferView"].is_number_unsigned() || v >= views.size() || !views[v].is_object()) {
      return fail(Errc::parse, file + ": an image names a buffer view that does not exist");
    }
    const std::uint64_t b = number(views[v], "buffer"), offset = number(views[v], "byteOffset"), length = number(views[v], "byteLength");
    if (b >= buffers.size() || offset > number(buffers[b], "byteLength") || length > number(buffers[b], "byteLength") - offset) {
      return fail(Errc::parse, file + ": buffer view " + std::to_string(v) + " of an image reaches past its buffer");
    }
  }
  return {};
}

Status check_document(std::string_view bytes, const std::string& file) {
  auto text = json_of(bytes, file);
  if (!text) return tl::unexpected(text.error());
  bool too_deep = false;
  const nlohmann::json doc = nlohmann::json::parse(
      *text,
      [&](int depth, nlohmann::json::parse_event_t, nlohmann::json&) {
        too_deep = too_deep || depth > kMaxJsonDepth;
        return !too_deep;
      },
      false);
  if (too_deep) return fail(Errc::parse, file + ": its JSON nests deeper than " + std::to_string(kMaxJsonDepth) + " levels");
  if (doc.is_discarded() || !doc.is_object()) return fail(Errc::parse, file + ": not a glTF file (its JSON does not parse)");
  const auto asset = doc.find("asset");
  if (asset == doc.end() || !asset->is_object() || !asset->contains("version") || !(*asset)["version"].is_string()) {
    return fail(Errc::version, file + ": no asset.version (glTF 1.0, or not glTF); arkiosk reads glTF 2.x");
  }
  const std::string version = (*asset)["version"].get<std::string>();
  if (version.rfind("2.", 0) != 0) return fail(Errc::version, file + ": glTF version " + version + "; arkiosk reads glTF 2.x");
  if (const auto req = doc.find("extensionsRequired"); req != doc.end() && req->is_array()) {
    for (const auto& ext : *req) {
      if (ext.is_string() && !kSupported.count(ext.get<std::string>())) {
        return fail(Errc::parse, file + ": requires the extension " + ext.get<std::string>() + ", which arkiosk does not support");
      }
    }
  }
  if (const auto meshes = doc.find("meshes"); meshes != doc.end() && meshes->is_array()) {
    for (std::size_t i = 0; i < meshes->size(); ++i) {
      const auto& mesh = (*meshes)[i];
      if (!mesh.is_object() || !mesh.contains("primitives") || !mesh["primitives"].is_array()) {
        return fail(Errc::parse, file + ": mesh " + std::to_string(i) + " has no list of primitives (schema)");
      }
    }
  }
  return check_buffers_and_uris(doc, file);
}

std::string trimmed(std::string s) {
  while (!s.empty() && (s.back() == '\n' || s.back() == ' ')) s.pop_back();
  return s;
}

}  // namespace

Result<GltfModel> parse_gltf(std::string_view bytes, std::string_view source, const std::filesystem::path& base_dir) {
  const std::string file(source);
  if (auto ok = check_document(bytes, file); !ok) return tl::unexpected(ok.error());
  if (bytes.size() > std::numeric_limits<unsigned int>::max()) return fail(Errc::parse, file + ": larger than 4 GiB");
  tinygltf::Model model;
  tinygltf::TinyGLTF reader;
  std::string err, warn;
  const auto length = static_cast<unsigned int>(bytes.size());
  bool ok = false;
  try {  // tinygltf throws on some inputs (std::vector::at on a chunk it did not expect)
    ok = bytes.substr(0, 4) == "glTF"
             ? reader.LoadBinaryFromMemory(&model, &err, &warn, reinterpret_cast<const unsigned char*>(bytes.data()), length, base_dir.string())
             : reader.LoadASCIIFromString(&model, &err, &warn, bytes.data(), length, base_dir.string());
  } catch (const std::exception& e) {
    return fail(Errc::parse, file + ": " + e.what());
  }
  if (!ok) return fail(Errc::parse, file + ": " + trimmed(err.empty() ? warn : err));
  Loader l{model, file, {}, {}, {}};
  if (auto okf = check_features(l); !okf) return tl::unexpected(okf.error());
  for (int root : roots_of(model))
    if (auto okw = walk(l, root, Eigen::Matrix4d::Identity()); !okw) return tl::unexpected(okw.error());
  if (l.out.mesh.indices.empty()) {
    std::string why;
    for (const std::string& n : l.out.notes) why += "; " + n;
    return fail(Errc::parse, file + ": holds no triangles to draw" + why);
  }
  for (std::size_t i = 0; i < std::max<std::size_t>(model.materials.size(), 1); ++i) {
    if (model.materials.empty()) { l.out.look.materials.emplace_back(); break; }  // glTF's default material
    auto mat = gltf_detail::material_of(model, i, file);
    if (!mat) return tl::unexpected(mat.error());
    l.out.look.materials.push_back(std::move(*mat));
  }
  for (std::size_t i = 0; i < model.textures.size(); ++i) {
    auto t = gltf_detail::texture_of(model, i, file);
    if (!t) return tl::unexpected(t.error());
    l.out.look.textures.push_back(std::move(*t));
  }
  l.out.mesh.closed = is_closed(l.out.mesh);
  return std::move(l.out);
}

Result<GltfModel> load_gltf(const std::filesystem::path& path) {
  auto bytes = read_file(path);
  if (!bytes) return tl::unexpected(bytes.error());
  return parse_gltf(*bytes, path.string(), std::filesystem::absolute(path).parent_path());
}

}  // namespace arkiosk::render
