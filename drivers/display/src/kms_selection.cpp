#include "arkiosk/display/kms_selection.hpp"

#include <algorithm>
#include <array>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <optional>

namespace arkiosk::display {
namespace {

bool iequals(std::string_view a, std::string_view b) {
  return std::equal(a.begin(), a.end(), b.begin(), b.end(), [](char x, char y) {
    return std::tolower(static_cast<unsigned char>(x)) == std::tolower(static_cast<unsigned char>(y));
  });
}

std::string join(const std::vector<std::string>& items) {
  std::string out;
  for (const auto& s : items) out += (out.empty() ? "" : ", ") + s;
  return out.empty() ? "none" : out;
}

// "connected: HDMI-A-1, eDP-1; not connected: DP-1", for messages.
std::string list_connectors(const KmsResources& r) {
  std::vector<std::string> on, off;
  for (const auto& c : r.connectors) {
    const std::string name = connector_name(c.type, c.type_id);
    if (c.connection == Connection::connected) on.push_back(name);
    else off.push_back(name + (c.connection == Connection::unknown ? " (status unknown)" : ""));
  }
  std::string out = "connected: " + join(on);
  if (!off.empty()) out += "; not connected: " + join(off);
  return out;
}

std::string list_modes(const KmsConnector& c) {
  std::vector<std::string> names;
  for (const auto& m : c.modes) {
    std::string n = mode_name(m);
    if (std::find(names.begin(), names.end(), n) == names.end()) names.push_back(n);
  }
  return join(names);
}

bool has_format(const KmsPlane& p, std::uint32_t fourcc) {
  return std::find(p.formats.begin(), p.formats.end(), fourcc) != p.formats.end();
}

Result<std::size_t> choose_connector(const KmsResources& r, std::string_view wanted) {
  if (iequals(wanted, "auto")) {
    for (Connection status : {Connection::connected, Connection::unknown}) {
      for (std::size_t i = 0; i < r.connectors.size(); ++i)
        if (r.connectors[i].connection == status) return i;
    }
    return fail(Errc::not_found, "no connector is connected (" + list_connectors(r) +
                                     "): plug in a display or name a connector");
  }
  for (std::size_t i = 0; i < r.connectors.size(); ++i) {
    const auto& c = r.connectors[i];
    if (!iequals(connector_name(c.type, c.type_id), wanted)) continue;
    if (c.connection == Connection::disconnected) {
      return fail(Errc::not_found, "connector '" + std::string(wanted) + "' is not connected; " +
                                       list_connectors(r));
    }
    return i;
  }
  return fail(Errc::not_found,
              "connector '" + std::string(wanted) + "' not found; " + list_connectors(r));
}

Result<std::size_t> choose_mode(const KmsConnector& c, const ModeRequest& want, std::string_view text) {
  const std::string name = connector_name(c.type, c.type_id);
  if (c.modes.empty()) return fail(Errc::not_found, "connector " + name + " offers no modes");
  const auto area = [](const KmsMode& m) { return static_cast<long>(m.width) * m.height; };
  std::optional<std::size_t> best;
  if (want.automatic) {
    for (std::size_t i = 0; i < c.modes.size(); ++i) {
      const KmsMode& m = c.modes[i];
      if (m.interlaced) continue;
      if (m.preferred) return i;
      if (!best || area(m) > area(c.modes[*best]) ||
          (area(m) == area(c.modes[*best]) && m.refresh_mhz > c.modes[*best].refresh_mhz))
        best = i;
    }
    if (best) return *best;
    return fail(Errc::not_found, name + " offers only interlaced modes (" + list_modes(c) +
                                     "); name one, e.g. mode = \"" + mode_name(c.modes[0]) + "\"");
  }
  for (std::size_t i = 0; i < c.modes.size(); ++i) {
    const KmsMode& m = c.modes[i];
    if (m.width != want.width || m.height != want.height || m.interlaced != want.interlaced) continue;
    if (want.refresh_mhz > 0) {
      // The nearest refresh within 1 Hz: "60" finds 59.94 and 60.00, and takes 60.00.
      const int off = std::abs(m.refresh_mhz - want.refresh_mhz);
      if (off <= 1000 && (!best || off < std::abs(c.modes[*best].refresh_mhz - want.refresh_mhz)))
        best = i;
    } else if (m.preferred) {
      return i;
    } else if (!best || m.refresh_mhz > c.modes[*best].refresh_mhz) {
      best = i;
    }
  }
  if (best) return *best;
  return fail(Errc::not_found, "mode " + std::string(text) + " not offered by " + name +
                                   "; modes: " + list_modes(c));
}

}  // namespace

std::string connector_name(std::uint32_t type, std::uint32_t type_id) {
  // The kernel's names (drm_connector.c), indexed by DRM_MODE_CONNECTOR_*.
  static constexpr std::array<const char*, 21> names = {
      "Unknown", "VGA",  "DVI-I", "DVI-D", "DVI-A", "Composite", "SVIDEO", "LVDS",
      "Component", "DIN", "DP", "HDMI-A", "HDMI-B", "TV", "eDP", "Virtual", "DSI", "DPI",
      "Writeback", "SPI", "USB"};
  const std::string base = type < names.size() ? names[type] : "Unknown" + std::to_string(type);
  return base + "-" + std::to_string(type_id);
}

std::string mode_name(const KmsMode& m) {
  char hz[32];
  std::snprintf(hz, sizeof hz, "%.2f", m.refresh_mhz / 1000.0);
  std::string r = hz;  // "59.94", "60.00" -> "60"
  while (r.back() == '0') r.pop_back();
  if (r.back() == '.') r.pop_back();
  return std::to_string(m.width) + "x" + std::to_string(m.height) + (m.interlaced ? "i" : "") +
         "@" + r;
}

std::string fourcc_name(std::uint32_t f) {
  std::string s;
  for (int i = 0; i < 4; ++i) {
    const char c = static_cast<char>((f >> (8 * i)) & 0xff);
    s.push_back(c >= 32 && c < 127 ? c : '?');
  }
  return s;
}

Result<ModeRequest> parse_mode_request(std::string_view text) {
  const auto bad = [&](std::string_view why) {
    return fail(Errc::parse, "mode '" + std::string(text) + "': " + std::string(why) +
                                 "; expected auto, WIDTHxHEIGHT or WIDTHxHEIGHT@HZ "
                                 "(e.g. 1280x720@60, 720x576i@50)");
  };
  if (iequals(text, "auto")) return ModeRequest{};
  ModeRequest m;
  m.automatic = false;
  const char* p = text.data();
  const char* end = text.data() + text.size();
  auto number = [&](int& out) {
    const auto [next, ec] = std::from_chars(p, end, out);
    if (ec != std::errc() || next == p) return false;
    p = next;
    return true;
  };
  if (!number(m.width)) return bad("no width");
  if (p == end || (*p != 'x' && *p != 'X')) return bad("no 'x' after the width");
  ++p;
  if (!number(m.height)) return bad("no height");
  if (p != end && *p == 'i') {
    m.interlaced = true;
    ++p;
  }
  if (m.width < 1 || m.height < 1 || m.width > 16384 || m.height > 16384)
    return bad("width and height must be 1 to 16384");
  if (p == end) return m;
  if (*p != '@') return bad("unexpected '" + std::string(p, end) + "'");
  ++p;
  double hz = 0;
  const auto [next, ec] = std::from_chars(p, end, hz);
  if (ec != std::errc() || next != end || p == end) return bad("the refresh is not a number");
  if (!(hz >= 1 && hz <= 1000)) return bad("the refresh must be 1 to 1000 Hz");
  m.refresh_mhz = static_cast<int>(std::lround(hz * 1000));
  return m;
}

Result<OutputChoice> choose_output(const KmsResources& r, const OutputRequest& request) {
  auto wanted_mode = parse_mode_request(request.mode);
  if (!wanted_mode) return tl::unexpected(wanted_mode.error());
  auto connector = choose_connector(r, request.connector);
  if (!connector) return tl::unexpected(connector.error());
  const KmsConnector& c = r.connectors[*connector];
  auto mode = choose_mode(c, *wanted_mode, request.mode);
  if (!mode) return tl::unexpected(mode.error());

  // CRTCs the encoders can drive, the one already lit on this connector first.
  std::vector<std::size_t> crtcs;
  for (std::size_t i = 0; i < r.crtcs.size() && i < 32; ++i) {
    if (!(c.possible_crtcs & (1u << i))) continue;
    if (r.crtcs[i] == c.current_crtc_id) crtcs.insert(crtcs.begin(), i);
    else crtcs.push_back(i);
  }
  const std::string name = connector_name(c.type, c.type_id);
  if (crtcs.empty()) return fail(Errc::not_found, "no CRTC can drive " + name + " (its encoders offer none)");
  for (std::size_t crtc : crtcs) {
    for (std::size_t p = 0; p < r.planes.size(); ++p) {
      const KmsPlane& plane = r.planes[p];
      if (plane.type == PlaneType::primary && (plane.possible_crtcs & (1u << crtc)) &&
          has_format(plane, kFourccXrgb8888))
        return OutputChoice{*connector, *mode, crtc, p};
    }
  }
  std::vector<std::string> usable, primaries;
  for (std::size_t crtc : crtcs) usable.push_back(std::to_string(r.crtcs[crtc]));
  for (const KmsPlane& plane : r.planes) {
    if (plane.type != PlaneType::primary) continue;
    std::string s = std::to_string(plane.id) + " (CRTCs";
    for (std::size_t i = 0; i < r.crtcs.size() && i < 32; ++i)
      if (plane.possible_crtcs & (1u << i)) s += " " + std::to_string(r.crtcs[i]);
    s += ";";
    for (std::uint32_t f : plane.formats) s += " " + fourcc_name(f);
    primaries.push_back(s + ")");
  }
  return fail(Errc::not_found,
              "no primary plane scans out XR24 (XRGB8888) on a CRTC that can drive " + name +
                  " (CRTCs " + join(usable) + "); primary planes: " + join(primaries));
}

}  // namespace arkiosk::display
