#pragma once
// Choosing what to drive on a DRM/KMS card, as a pure function of plain structs: which
// connector, which mode, which CRTC and which primary plane. The device code gathers the
// card's resources into these structs; everything here is unit-tested without hardware.
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "arkiosk/core/error.hpp"

namespace arkiosk::display {

// DRM fourcc codes (drm_fourcc.h), kept here so this header needs no libdrm.
inline constexpr std::uint32_t kFourccXrgb8888 = 0x34325258;  // 'XR24'

enum class Connection { connected, disconnected, unknown };  // unknown: e.g. composite TV-out
enum class PlaneType { overlay, primary, cursor };            // DRM_PLANE_TYPE_* order

struct KmsMode {
  int width = 0;
  int height = 0;
  int refresh_mhz = 0;   // vertical refresh in millihertz (59940 for 59.94 Hz); fields for interlaced
  bool preferred = false;
  bool interlaced = false;
};

struct KmsConnector {
  std::uint32_t id = 0;
  std::uint32_t type = 0;     // DRM_MODE_CONNECTOR_*
  std::uint32_t type_id = 0;  // 1 for the first of its type
  Connection connection = Connection::disconnected;
  std::vector<KmsMode> modes;
  std::uint32_t possible_crtcs = 0;  // union of its encoders' masks, bit i = crtcs[i]
  std::uint32_t current_crtc_id = 0; // the CRTC driving it now (0: none), preferred to avoid a pipe switch
};

struct KmsPlane {
  std::uint32_t id = 0;
  PlaneType type = PlaneType::overlay;
  std::uint32_t possible_crtcs = 0;  // bit i = crtcs[i]
  std::vector<std::uint32_t> formats;
};

struct KmsResources {
  std::vector<KmsConnector> connectors;
  std::vector<std::uint32_t> crtcs;  // CRTC object ids, in the card's order (the bitmasks index this)
  std::vector<KmsPlane> planes;
};

// What the user asked for: connector "auto" or a name ("HDMI-A-1", any case); mode "auto"
// or "WIDTHxHEIGHT", "WIDTHxHEIGHT@HZ", with an "i" after the height for an interlaced mode.
struct OutputRequest {
  std::string connector = "auto";
  std::string mode = "auto";
};

struct OutputChoice {
  std::size_t connector = 0;  // indices into KmsResources
  std::size_t mode = 0;       // into connectors[connector].modes
  std::size_t crtc = 0;
  std::size_t plane = 0;
};

// The kernel's connector name: type name and type id, "HDMI-A-1", "Composite-1", "eDP-1".
std::string connector_name(std::uint32_t type, std::uint32_t type_id);
// "1280x720@60", "1920x1080@59.94", "720x576i@50".
std::string mode_name(const KmsMode& mode);
// A fourcc as its four characters, "XR24".
std::string fourcc_name(std::uint32_t fourcc);

struct ModeRequest {
  bool automatic = true;
  int width = 0;
  int height = 0;
  bool interlaced = false;
  int refresh_mhz = 0;  // 0: any refresh
};
// Parses "auto", "1280x720", "1280x720@60", "1920x1080@59.94", "720x576i@50".
Result<ModeRequest> parse_mode_request(std::string_view text);

// Connector "auto": the first connected connector, else the first with unknown status
// (composite outputs often report that); a named one must not be disconnected.
// Mode "auto": the preferred progressive mode, else the largest progressive one (then the
// highest refresh); interlaced modes only when asked for by an "i". "WxH": the preferred
// mode if it has that size, else the highest refresh; "WxH@HZ": the nearest refresh
// within 1 Hz. The CRTC is one the connector's encoders can drive (the one driving it now
// first) with a primary plane for it that scans out XRGB8888.
// Errors list what is there: connectors, modes, CRTCs and planes.
Result<OutputChoice> choose_output(const KmsResources& resources, const OutputRequest& request);

}  // namespace arkiosk::display
