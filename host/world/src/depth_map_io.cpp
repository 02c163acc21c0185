#include "arkiosk/world/depth_map_io.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

#include <opencv2/imgcodecs.hpp>

#include "arkiosk/core/file.hpp"

namespace arkiosk::world {
namespace {

constexpr char kMagic[7] = {'A', 'K', 'D', 'E', 'P', 'T', 'H'};
constexpr std::uint8_t kAkdVersion = 1;

bool is_png(const std::filesystem::path& p) { return p.extension() == ".png"; }
bool is_akd(const std::filesystem::path& p) { return p.extension() == ".akd"; }

void put_u32(std::string& out, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) out.push_back(static_cast<char>((v >> (8 * i)) & 0xFF));
}

std::uint32_t get_u32(const char* p) {
  std::uint32_t v = 0;
  for (int i = 0; i < 4; ++i) v |= static_cast<std::uint32_t>(static_cast<unsigned char>(p[i])) << (8 * i);
  return v;
}


}  // namespace

Status write_depth_map(const DepthMap& d, const std::filesystem::path& path) {
  const auto n = static_cast<std::size_t>(d.size.width) * static_cast<std::size_t>(d.size.height);
  if (d.size.width <= 0 || d.size.height <= 0 || d.z_m.size() != n) {
    return fail(Errc::invalid_argument, "the depth map's values do not match its size");
  }
  std::string bytes;
  if (is_akd(path)) {
    bytes.append(kMagic, sizeof kMagic);
    bytes.push_back(static_cast<char>(kAkdVersion));
    put_u32(bytes, static_cast<std::uint32_t>(d.size.width));
    put_u32(bytes, static_cast<std::uint32_t>(d.size.height));
    for (float z : d.z_m) {
      std::uint32_t bits;
      std::memcpy(&bits, &z, 4);
      put_u32(bytes, bits);
    }
  } else if (is_png(path)) {
    cv::Mat mm(d.size.height, d.size.width, CV_16UC1);
    for (int v = 0; v < d.size.height; ++v)
      for (int u = 0; u < d.size.width; ++u) {
        const float z = d.z_m[static_cast<std::size_t>(v * d.size.width + u)];
        const double millimetres = std::isfinite(z) && z > 0 ? std::round(1000.0 * z) : 0.0;
        mm.at<std::uint16_t>(v, u) = static_cast<std::uint16_t>(std::min(millimetres, 65535.0));
      }
    std::vector<unsigned char> png;
    if (!cv::imencode(".png", mm, png)) return fail(Errc::io, path.string() + ": PNG encoding failed");
    bytes.assign(png.begin(), png.end());
  } else {
    return fail(Errc::invalid_argument, path.string() + ": a depth map is written as .png (16-bit mm) or .akd (float32 m)");
  }
  if (auto ok = write_file_atomically(path, bytes); !ok) {
    return fail(ok.error().code, path.string() + ": cannot write the depth map: " + ok.error().message);
  }
  return {};
}

Result<DepthMap> read_depth_map(const std::filesystem::path& path) {
  auto bytes = read_file(path);
  if (!bytes) return tl::unexpected(bytes.error());
  return decode_depth_map(*bytes, path);
}

Result<DepthMap> decode_depth_map(std::string_view b, const std::filesystem::path& path) {
  DepthMap d;
  if (is_akd(path)) {
    if (b.size() < 16 || std::memcmp(b.data(), kMagic, sizeof kMagic) != 0) {
      return fail(Errc::parse, path.string() + ": not an arkiosk depth map (no AKDEPTH header)");
    }
    if (static_cast<std::uint8_t>(b[7]) != kAkdVersion) {
      return fail(Errc::version, path.string() + ": depth map version " + std::to_string(static_cast<int>(static_cast<std::uint8_t>(b[7]))) +
                                     " is not supported; this build reads version 1");
    }
    const std::uint32_t w = get_u32(&b[8]), h = get_u32(&b[12]);
    if (w == 0 || h == 0 || w > 16384 || h > 16384 || b.size() != 16 + 4ull * w * h) {
      return fail(Errc::parse, path.string() + ": the header's size " + std::to_string(w) + "x" +
                                   std::to_string(h) + " does not match the file's length");
    }
    d.size = {static_cast<int>(w), static_cast<int>(h)};
    d.z_m.resize(static_cast<std::size_t>(w) * h);
    for (std::size_t i = 0; i < d.z_m.size(); ++i) {
      const std::uint32_t bits = get_u32(&b[16 + 4 * i]);
      std::memcpy(&d.z_m[i], &bits, 4);
    }
    return d;
  }
  if (is_png(path)) {
    const std::vector<unsigned char> data(b.begin(), b.end());
    cv::Mat mm;
    // OpenCV picks its decoder by content, not by name: only PNG bytes may reach it (a
    // ".png" holding DICOM made GDCM assert and abort; found by fuzz_render_files).
    static constexpr unsigned char kPngSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
    const bool png_bytes = data.size() >= 8 && std::equal(kPngSignature, kPngSignature + 8, data.begin());
    try {
      if (png_bytes) mm = cv::imdecode(data, cv::IMREAD_UNCHANGED);
    } catch (const cv::Exception&) {
      mm = cv::Mat();  // a damaged image: refused below like any other non-depth PNG
    }
    if (mm.empty() || mm.type() != CV_16UC1) {
      return fail(Errc::parse, path.string() + ": a PNG depth map must be 16-bit greyscale (millimetres)");
    }
    d.size = {mm.cols, mm.rows};
    d.z_m.resize(static_cast<std::size_t>(mm.cols) * static_cast<std::size_t>(mm.rows));
    for (int v = 0; v < mm.rows; ++v)
      for (int u = 0; u < mm.cols; ++u)
        d.z_m[static_cast<std::size_t>(v * mm.cols + u)] = 1e-3f * static_cast<float>(mm.at<std::uint16_t>(v, u));
    return d;
  }
  return fail(Errc::invalid_argument, path.string() + ": a depth map is .png (16-bit mm) or .akd (float32 m)");
}

}  // namespace arkiosk::world
