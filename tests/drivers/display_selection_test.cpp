// The display driver's pure parts: choosing a KMS output against canned card resources,
// the mode-string parser, names, and the letterbox rectangle.
#include <gtest/gtest.h>

#include "arkiosk/display/display.hpp"
#include "arkiosk/display/kms_selection.hpp"

namespace arkiosk::display {
namespace {

constexpr std::uint32_t kHdmiA = 11, kDp = 10, kComposite = 5, kEdp = 14;
constexpr std::uint32_t kArgb8888 = 0x34325241;  // 'AR24'
constexpr std::uint32_t kRgb565 = 0x36314752;    // 'RG16'

KmsMode mode(int w, int h, int mhz, bool preferred = false, bool interlaced = false) {
  return KmsMode{w, h, mhz, preferred, interlaced};
}

// A card with three CRTCs (40, 41, 42): CRTC 41's primary plane cannot scan out XR24.
KmsResources card() {
  KmsResources r;
  r.crtcs = {40, 41, 42};
  r.connectors = {
      {100, kHdmiA, 1, Connection::disconnected, {mode(1024, 768, 60000, true)}, 0b001, 0},
      {101, kHdmiA, 2, Connection::connected,
       {mode(1920, 1080, 60000, true), mode(1920, 1080, 50000), mode(1280, 720, 60000),
        mode(1280, 720, 59940), mode(1920, 1080, 60000, false, true)},
       0b011, 0},
      {102, kDp, 1, Connection::connected,
       {mode(2560, 1440, 60000), mode(3840, 2160, 30000), mode(3840, 2160, 60000), mode(1280, 720, 60000)},
       0b110, 0},
      {103, kComposite, 1, Connection::unknown,
       {mode(720, 576, 50000, false, true), mode(720, 480, 59940, true, true)}, 0b001, 0},
  };
  r.planes = {
      {31, PlaneType::primary, 0b001, {kFourccXrgb8888, kArgb8888}},
      {32, PlaneType::primary, 0b010, {kArgb8888, kRgb565}},
      {33, PlaneType::overlay, 0b111, {kFourccXrgb8888}},
      {34, PlaneType::cursor, 0b111, {kArgb8888}},
      {35, PlaneType::primary, 0b100, {kRgb565, kFourccXrgb8888}},
  };
  return r;
}

OutputChoice choose(const KmsResources& r, std::string connector, std::string mode) {
  auto c = choose_output(r, {std::move(connector), std::move(mode)});
  EXPECT_TRUE(c.has_value()) << c.error().message;
  return c.value_or(OutputChoice{});
}

std::string choose_error(const KmsResources& r, std::string connector, std::string mode) {
  auto c = choose_output(r, {std::move(connector), std::move(mode)});
  EXPECT_FALSE(c.has_value());
  return c ? std::string() : c.error().message;
}

TEST(DisplayKmsSelection, AutoTakesTheFirstConnectedConnectorAndItsPreferredMode) {
  const KmsResources r = card();
  const OutputChoice c = choose(r, "auto", "auto");
  EXPECT_EQ(c.connector, 1u);  // HDMI-A-1 is disconnected
  EXPECT_EQ(c.mode, 0u);       // 1920x1080@60, preferred
  EXPECT_EQ(r.crtcs[c.crtc], 40u);
  EXPECT_EQ(r.planes[c.plane].id, 31u);
}

TEST(DisplayKmsSelection, ConnectorNamesMatchWhateverTheCase) {
  const KmsResources r = card();
  EXPECT_EQ(choose(r, "dp-1", "auto").connector, 2u);
  EXPECT_EQ(choose(r, "HDMI-a-2", "auto").connector, 1u);
}

TEST(DisplayKmsSelection, WithoutAPreferredModeTheLargestThenTheFastestWins) {
  const KmsResources r = card();
  const OutputChoice c = choose(r, "DP-1", "auto");
  EXPECT_EQ(c.mode, 2u);  // 3840x2160@60 over 3840x2160@30 and 2560x1440@60
  // CRTC 41's primary plane has no XR24, so DP-1 (CRTCs 41, 42) gets 42 and plane 35.
  EXPECT_EQ(r.crtcs[c.crtc], 42u);
  EXPECT_EQ(r.planes[c.plane].id, 35u);
}

TEST(DisplayKmsSelection, AutoNeverChoosesAnInterlacedMode) {
  KmsResources r = card();
  r.connectors[1].modes = {mode(1920, 1080, 60000, true, true), mode(1280, 720, 60000),
                           mode(1920, 1080, 30000, false, true)};
  EXPECT_EQ(choose(r, "auto", "auto").mode, 1u);
  // A connector with interlaced modes only says so and shows how to ask for one.
  EXPECT_EQ(choose_error(r, "Composite-1", "auto"),
            "Composite-1 offers only interlaced modes (720x576i@50, 720x480i@59.94); "
            "name one, e.g. mode = \"720x576i@50\"");
}

TEST(DisplayKmsSelection, AnInterlacedModeIsChosenWhenAskedForByItsI) {
  const KmsResources r = card();
  EXPECT_EQ(choose(r, "Composite-1", "720x576i").mode, 0u);
  EXPECT_EQ(choose(r, "Composite-1", "720x480i@59.94").mode, 1u);
  EXPECT_EQ(choose(r, "HDMI-A-2", "1920x1080i").mode, 4u);
  EXPECT_EQ(choose(r, "HDMI-A-2", "1920x1080").mode, 0u);  // no "i": the progressive one
}

TEST(DisplayKmsSelection, ASizeTakesThePreferredModeElseTheHighestRefresh) {
  const KmsResources r = card();
  EXPECT_EQ(choose(r, "HDMI-A-2", "1920x1080").mode, 0u);  // preferred
  EXPECT_EQ(choose(r, "HDMI-A-2", "1280x720").mode, 2u);   // 60 over 59.94
}

TEST(DisplayKmsSelection, ARefreshMatchesTheNearestWithinOneHertz) {
  const KmsResources r = card();
  EXPECT_EQ(choose(r, "HDMI-A-2", "1280x720@60").mode, 2u);
  EXPECT_EQ(choose(r, "HDMI-A-2", "1280x720@59.94").mode, 3u);
  EXPECT_EQ(choose(r, "HDMI-A-2", "1280x720@59.5").mode, 3u);  // 0.44 Hz off, 60 is 0.5 off
  EXPECT_EQ(choose(r, "HDMI-A-2", "1920x1080@50").mode, 1u);
  EXPECT_EQ(choose(r, "HDMI-A-2", "1280x720@61").mode, 2u);
  EXPECT_EQ(choose_error(r, "HDMI-A-2", "1280x720@58"),
            "mode 1280x720@58 not offered by HDMI-A-2; modes: 1920x1080@60, 1920x1080@50, "
            "1280x720@60, 1280x720@59.94, 1920x1080i@60");
}

TEST(DisplayKmsSelection, AMissingConnectorListsWhatIsThere) {
  const KmsResources r = card();
  EXPECT_EQ(choose_error(r, "eDP-1", "auto"),
            "connector 'eDP-1' not found; connected: HDMI-A-2, DP-1; not connected: HDMI-A-1, "
            "Composite-1 (status unknown)");
  EXPECT_EQ(choose_error(r, "HDMI-A-1", "auto"),
            "connector 'HDMI-A-1' is not connected; connected: HDMI-A-2, DP-1; not connected: "
            "HDMI-A-1, Composite-1 (status unknown)");
}

TEST(DisplayKmsSelection, AutoFallsBackToAConnectorOfUnknownStatus) {
  KmsResources r = card();
  r.connectors[1].connection = Connection::disconnected;
  r.connectors[2].connection = Connection::disconnected;
  const OutputChoice c = choose(r, "auto", "720x480i");
  EXPECT_EQ(c.connector, 3u);
  r.connectors[3].connection = Connection::disconnected;
  EXPECT_EQ(choose_error(r, "auto", "auto"),
            "no connector is connected (connected: none; not connected: HDMI-A-1, HDMI-A-2, DP-1, "
            "Composite-1): plug in a display or name a connector");
}

TEST(DisplayKmsSelection, TheCrtcDrivingTheConnectorNowComesFirst) {
  KmsResources r = card();
  r.planes[1].formats.push_back(kFourccXrgb8888);  // CRTC 41's primary can now scan out XR24
  EXPECT_EQ(r.crtcs[choose(r, "HDMI-A-2", "auto").crtc], 40u);
  r.connectors[1].current_crtc_id = 41;
  const OutputChoice c = choose(r, "HDMI-A-2", "auto");
  EXPECT_EQ(r.crtcs[c.crtc], 41u);
  EXPECT_EQ(r.planes[c.plane].id, 32u);
}

TEST(DisplayKmsSelection, NoUsablePlaneOrCrtcIsExplained) {
  KmsResources r = card();
  r.connectors[1].possible_crtcs = 0b010;  // only CRTC 41, whose primary has no XR24
  EXPECT_EQ(choose_error(r, "HDMI-A-2", "auto"),
            "no primary plane scans out XR24 (XRGB8888) on a CRTC that can drive HDMI-A-2 (CRTCs 41); "
            "primary planes: 31 (CRTCs 40; XR24 AR24), 32 (CRTCs 41; AR24 RG16), 35 (CRTCs 42; RG16 XR24)");
  r.connectors[1].possible_crtcs = 0b1000;  // an index past the card's CRTCs
  EXPECT_EQ(choose_error(r, "HDMI-A-2", "auto"), "no CRTC can drive HDMI-A-2 (its encoders offer none)");
  r.connectors[1].modes.clear();
  EXPECT_EQ(choose_error(r, "HDMI-A-2", "auto"), "connector HDMI-A-2 offers no modes");
}

TEST(DisplayKmsSelection, ABadModeStringFailsBeforeAnythingIsChosen) {
  const KmsResources r = card();
  const std::string e = choose_error(r, "no-such-connector", "1280x720@sixty");
  EXPECT_NE(e.find("mode '1280x720@sixty'"), std::string::npos) << e;
}

TEST(DisplayModeRequest, ParsesAutoSizesRefreshesAndInterlace) {
  auto a = parse_mode_request("AUTO");
  ASSERT_TRUE(a);
  EXPECT_TRUE(a->automatic);
  auto m = parse_mode_request("1920x1080@59.94");
  ASSERT_TRUE(m) << m.error().message;
  EXPECT_FALSE(m->automatic);
  EXPECT_EQ(m->width, 1920);
  EXPECT_EQ(m->height, 1080);
  EXPECT_EQ(m->refresh_mhz, 59940);
  EXPECT_FALSE(m->interlaced);
  auto i = parse_mode_request("720X576i@50");
  ASSERT_TRUE(i) << i.error().message;
  EXPECT_TRUE(i->interlaced);
  EXPECT_EQ(i->refresh_mhz, 50000);
  auto s = parse_mode_request("1280x720");
  ASSERT_TRUE(s);
  EXPECT_EQ(s->refresh_mhz, 0);
}

TEST(DisplayModeRequest, RejectsMalformedStringsSayingWhatIsExpected) {
  for (const char* bad : {"", "1280", "1280x", "x720", "1280*720", "1280x720@", "1280x720@sixty",
                          "1280x720@60Hz", "1280x720p", "0x720", "99999x1", "1280x720@0",
                          "1280x720@-60", "-1280x720", " 1280x720"}) {
    auto m = parse_mode_request(bad);
    ASSERT_FALSE(m) << bad;
    EXPECT_EQ(m.error().code, Errc::parse);
    EXPECT_NE(m.error().message.find("mode '" + std::string(bad) + "'"), std::string::npos) << m.error().message;
    EXPECT_NE(m.error().message.find("expected auto, WIDTHxHEIGHT or WIDTHxHEIGHT@HZ"), std::string::npos);
  }
  EXPECT_EQ(parse_mode_request("1280x720@60Hz").error().message,
            "mode '1280x720@60Hz': the refresh is not a number; expected auto, WIDTHxHEIGHT or "
            "WIDTHxHEIGHT@HZ (e.g. 1280x720@60, 720x576i@50)");
}

TEST(DisplayKmsNames, ConnectorsModesAndFormatsReadAsTheKernelWritesThem) {
  EXPECT_EQ(connector_name(kHdmiA, 1), "HDMI-A-1");
  EXPECT_EQ(connector_name(kComposite, 1), "Composite-1");
  EXPECT_EQ(connector_name(kEdp, 1), "eDP-1");
  EXPECT_EQ(connector_name(kDp, 2), "DP-2");
  EXPECT_EQ(connector_name(99, 1), "Unknown99-1");
  EXPECT_EQ(mode_name(mode(1280, 720, 60000)), "1280x720@60");
  EXPECT_EQ(mode_name(mode(1280, 720, 59940)), "1280x720@59.94");
  EXPECT_EQ(mode_name(mode(1920, 1080, 23976)), "1920x1080@23.98");
  EXPECT_EQ(mode_name(mode(720, 576, 50000, false, true)), "720x576i@50");
  EXPECT_EQ(fourcc_name(kFourccXrgb8888), "XR24");
  EXPECT_EQ(fourcc_name(kRgb565), "RG16");
}

TEST(DisplayFitRect, KeepsTheAspectRatioAndCentres) {
  const auto expect_rect = [](ImageSize src, ImageSize dst, Rect want) {
    const Rect r = fit_rect(src, dst);
    EXPECT_EQ(r.x, want.x) << src.width << "x" << src.height << " in " << dst.width << "x" << dst.height;
    EXPECT_EQ(r.y, want.y);
    EXPECT_EQ(r.width, want.width);
    EXPECT_EQ(r.height, want.height);
  };
  expect_rect({1280, 720}, {1280, 720}, {0, 0, 1280, 720});    // same size
  expect_rect({640, 360}, {1920, 1080}, {0, 0, 1920, 1080});   // same aspect, scaled
  expect_rect({640, 480}, {1280, 720}, {160, 0, 960, 720});    // 4:3 on 16:9: pillarbox
  expect_rect({1280, 720}, {640, 480}, {0, 60, 640, 360});     // 16:9 on 4:3: letterbox
  expect_rect({64, 48}, {200, 100}, {33, 0, 133, 100});        // 133.33 rounds to 133
  expect_rect({1920, 1080}, {720, 576}, {0, 85, 720, 405});    // onto PAL composite
  expect_rect({1, 1000}, {100, 10}, {49, 0, 1, 10});           // never thinner than a pixel
  expect_rect({1000, 1}, {10, 100}, {0, 49, 10, 1});
}

TEST(DisplayFitRect, IsEmptyForEmptySizes) {
  for (auto [src, dst] : {std::pair<ImageSize, ImageSize>{{0, 10}, {10, 10}},
                          {{10, 10}, {10, 0}}, {{-5, 10}, {10, 10}}}) {
    const Rect r = fit_rect(src, dst);
    EXPECT_EQ(r.width, 0);
    EXPECT_EQ(r.height, 0);
  }
}

}  // namespace
}  // namespace arkiosk::display
