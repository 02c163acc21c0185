// The tracker's USB descriptors against the USB 2.0 and HID 1.11 rules they must keep
// and against the protocol they serve: the descriptor chain adds up to wTotalLength,
// the HID descriptor names the report descriptor's true length, and the interrupt
// endpoint carries a whole pose report each millisecond (the top report rate).
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "arkiosk/firmware/tracker.h"
#include "arkiosk/firmware/usb_descriptors.h"

namespace {

unsigned u16(const std::uint8_t* p) { return unsigned(p[0]) | (unsigned(p[1]) << 8); }

TEST(UsbDescriptors, TheDeviceDescriptorNamesTheTrackerAndItsFirmware) {
  std::size_t n = 0;
  const std::uint8_t* d = akt_usb_device_descriptor(&n);
  ASSERT_EQ(n, 18u);
  EXPECT_EQ(d[0], 18);
  EXPECT_EQ(d[1], AKT_USB_DT_DEVICE);
  EXPECT_EQ(u16(d + 2), 0x0200u);
  EXPECT_EQ(d[7], 64);  // a full-speed control endpoint may be 8, 16, 32 or 64
  EXPECT_EQ(u16(d + 8), AKT_USB_VID);
  EXPECT_EQ(u16(d + 10), AKT_USB_PID);
  EXPECT_EQ(u16(d + 12), AKT_FIRMWARE_VERSION);
  EXPECT_EQ(d[17], 1);
}

TEST(UsbDescriptors, TheConfigurationChainAddsUpAndItsEndpointCarriesAReportEachMillisecond) {
  std::size_t n = 0;
  const std::uint8_t* c = akt_usb_config_descriptor(&n);
  ASSERT_GE(n, 9u);
  EXPECT_EQ(c[1], AKT_USB_DT_CONFIG);
  EXPECT_EQ(u16(c + 2), n);
  std::size_t report_length = 0;
  akt_report_descriptor(&report_length);
  unsigned interfaces = 0, endpoints = 0, hid = 0;
  std::size_t at = 0;
  while (at < n) {
    const std::uint8_t* item = c + at;
    ASSERT_GE(item[0], 2u) << "a descriptor of length " << int(item[0]) << " at byte " << at;
    ASSERT_LE(at + item[0], n) << "the descriptor at byte " << at << " runs past wTotalLength";
    switch (item[1]) {
      case AKT_USB_DT_INTERFACE:
        ++interfaces;
        EXPECT_EQ(item[4], 1) << "bNumEndpoints";
        EXPECT_EQ(item[5], 0x03) << "HID class";
        break;
      case AKT_USB_DT_HID:
        ++hid;
        EXPECT_EQ(u16(item + 2), 0x0111u);
        EXPECT_EQ(item[6], AKT_USB_DT_HID_REPORT);
        EXPECT_EQ(u16(item + 7), report_length) << "the HID descriptor's report length";
        break;
      case AKT_USB_DT_ENDPOINT:
        ++endpoints;
        EXPECT_EQ(item[2], AKT_USB_IN_ENDPOINT);
        EXPECT_EQ(item[3] & 0x03, 0x03) << "interrupt";
        EXPECT_GE(u16(item + 4), unsigned(AKT_POSE_REPORT_SIZE));
        EXPECT_LE(u16(item + 4), 64u) << "full speed allows 64 bytes an interrupt packet";
        // Full speed: bInterval in 1 ms frames. One report per frame is the top rate.
        EXPECT_EQ(1000u / item[6], unsigned(AKT_RATE_MAX_HZ));
        break;
      default:
        EXPECT_EQ(item[1], AKT_USB_DT_CONFIG) << "an unexpected descriptor at byte " << at;
    }
    at += item[0];
  }
  EXPECT_EQ(at, n);
  EXPECT_EQ(interfaces, unsigned(c[4]));
  EXPECT_EQ(hid, 1u);
  EXPECT_EQ(endpoints, 1u);
}

TEST(UsbDescriptors, StringsAreUtf16AndAnUnknownIndexOrASmallBufferGetsNone) {
  std::uint8_t out[255];
  ASSERT_EQ(akt_usb_string_descriptor(0, "", out, sizeof out), 4u);
  EXPECT_EQ(u16(out + 2), 0x0409u);
  const std::size_t n = akt_usb_string_descriptor(AKT_USB_STRING_SERIAL, "AKT-0123456789ABCDEF", out, sizeof out);
  ASSERT_EQ(n, 2u + 2u * AKT_SERIAL_LENGTH) << "the serial is cut to the protocol's 16 characters";
  std::string serial;
  for (std::size_t i = 2; i < n; i += 2) {
    EXPECT_EQ(out[i + 1], 0);
    serial += char(out[i]);
  }
  EXPECT_EQ(serial, "AKT-0123456789AB");
  const std::size_t product = akt_usb_string_descriptor(AKT_USB_STRING_PRODUCT, "", out, sizeof out);
  EXPECT_EQ(product, 2u + 2u * std::string(AKT_USB_PRODUCT).size());
  EXPECT_EQ(akt_usb_string_descriptor(4, "", out, sizeof out), 0u);
  EXPECT_EQ(akt_usb_string_descriptor(AKT_USB_STRING_PRODUCT, "", out, 10), 0u);
}

}  // namespace
