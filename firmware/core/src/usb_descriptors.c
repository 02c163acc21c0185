#include "arkiosk/firmware/usb_descriptors.h"

#include "arkiosk/firmware/tracker.h"
#include "arkiosk/protocol/tracker.h"

#define LO(x) ((uint8_t)((x) & 0xFFu))
#define HI(x) ((uint8_t)(((x) >> 8) & 0xFFu))

static const uint8_t device_descriptor[18] = {
    18, AKT_USB_DT_DEVICE,
    LO(0x0200u), HI(0x0200u), /* bcdUSB 2.0 */
    0x00, 0x00, 0x00,         /* class per interface */
    AKT_USB_EP0_SIZE,
    LO(AKT_USB_VID), HI(AKT_USB_VID),
    LO(AKT_USB_PID), HI(AKT_USB_PID),
    LO(AKT_FIRMWARE_VERSION), HI(AKT_FIRMWARE_VERSION), /* bcdDevice */
    AKT_USB_STRING_MANUFACTURER, AKT_USB_STRING_PRODUCT, AKT_USB_STRING_SERIAL,
    1, /* bNumConfigurations */
};

/* The HID descriptor below gives the length of the protocol header's report
 * descriptor (akt_report_descriptor()); tests/firmware/usb_descriptors_test.cpp checks
 * that the two agree. */
#define REPORT_DESCRIPTOR_LENGTH 47u
#define CONFIG_TOTAL_LENGTH (9u + 9u + 9u + 7u)

static const uint8_t config_descriptor[CONFIG_TOTAL_LENGTH] = {
    /* configuration */
    9, AKT_USB_DT_CONFIG, LO(CONFIG_TOTAL_LENGTH), HI(CONFIG_TOTAL_LENGTH),
    1,                    /* bNumInterfaces */
    AKT_USB_CONFIG_VALUE, /* bConfigurationValue */
    0,                    /* iConfiguration */
    0x80,                 /* bus powered */
    AKT_USB_MAX_POWER_MA / 2,
    /* interface 0: HID, no boot protocol */
    9, AKT_USB_DT_INTERFACE, 0, 0, 1 /* one endpoint */, 0x03, 0x00, 0x00, 0,
    /* HID 1.11, no country, one report descriptor */
    9, AKT_USB_DT_HID, LO(0x0111u), HI(0x0111u), 0, 1, AKT_USB_DT_HID_REPORT,
    LO(REPORT_DESCRIPTOR_LENGTH), HI(REPORT_DESCRIPTOR_LENGTH),
    /* endpoint 1 IN, interrupt */
    7, AKT_USB_DT_ENDPOINT, AKT_USB_IN_ENDPOINT, 0x03, LO(AKT_USB_IN_PACKET_SIZE),
    HI(AKT_USB_IN_PACKET_SIZE), AKT_USB_IN_INTERVAL_MS,
};

const uint8_t* akt_usb_device_descriptor(size_t* length) {
  *length = sizeof device_descriptor;
  return device_descriptor;
}

const uint8_t* akt_usb_config_descriptor(size_t* length) {
  *length = sizeof config_descriptor;
  return config_descriptor;
}

/* ASCII into a string descriptor: each character a UTF-16LE code unit. */
static size_t ascii_string(const char* text, size_t max_chars, uint8_t* out, size_t capacity) {
  size_t n = 0;
  while (n < max_chars && text[n] != '\0') ++n;
  const size_t length = 2u + 2u * n;
  if (length > capacity || length > 255u) return 0;
  out[0] = (uint8_t)length;
  out[1] = AKT_USB_DT_STRING;
  for (size_t i = 0; i < n; ++i) {
    out[2u + 2u * i] = (uint8_t)text[i];
    out[3u + 2u * i] = 0;
  }
  return length;
}

size_t akt_usb_string_descriptor(uint8_t index, const char* serial, uint8_t* out,
                                 size_t capacity) {
  switch (index) {
    case 0:
      if (capacity < 4u) return 0;
      out[0] = 4;
      out[1] = AKT_USB_DT_STRING;
      out[2] = LO(0x0409u); /* English (United States) */
      out[3] = HI(0x0409u);
      return 4;
    case AKT_USB_STRING_MANUFACTURER:
      return ascii_string(AKT_USB_MANUFACTURER, 64, out, capacity);
    case AKT_USB_STRING_PRODUCT:
      return ascii_string(AKT_USB_PRODUCT, 64, out, capacity);
    case AKT_USB_STRING_SERIAL:
      return ascii_string(serial, AKT_SERIAL_LENGTH, out, capacity);
    default:
      return 0;
  }
}
