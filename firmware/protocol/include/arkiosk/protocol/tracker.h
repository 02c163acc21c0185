/*
 * The arkiosk 6D tracker's USB HID wire format: the single source of truth, included
 * by the firmware (C11, freestanding) and by the host driver (C++20).
 *
 * Every multi-byte field is little-endian and packed at the byte offsets below; code
 * reads and writes them with the helpers here, never by casting a struct onto bytes.
 * docs/tracker-protocol.md shows the same layout as tables.
 */
#ifndef ARKIOSK_PROTOCOL_TRACKER_H
#define ARKIOSK_PROTOCOL_TRACKER_H

#include <stddef.h>
#include <stdint.h>

/* The host refuses a device whose protocol version differs from its own. */
#define AKT_PROTOCOL_VERSION 1u

/* pid.codes' open-source VID with one of its test PIDs; a product registers its own. */
#define AKT_USB_VID 0x1209u
#define AKT_USB_PID 0x000Au

/* Receivers: the camera's, the tracked object's and the pointer's. */
#define AKT_RECEIVER_CAMERA 0u
#define AKT_RECEIVER_OBJECT 1u
#define AKT_RECEIVER_POINTER 2u
#define AKT_RECEIVER_COUNT 3u

/* Report IDs. */
#define AKT_REPORT_POSE 0x01u   /* input: poses of all receivers */
#define AKT_REPORT_INFO 0x02u   /* feature, get: versions, serial, receivers, rates */
#define AKT_REPORT_RATE 0x03u   /* feature, get/set: report rate in Hz */
#define AKT_REPORT_CONFIG 0x04u /* feature, get/set: the small configuration */

/* Units. Position: signed 24-bit counts of 10 µm (range ±83.886 m). Orientation: a
 * unit quaternion (w, x, y, z) in Q14, 16384 = 1.0. Device time: µs, wraps at 2^32. */
#define AKT_POSITION_UNIT_UM 10
#define AKT_POSITION_MAX 8388607L
#define AKT_POSITION_MIN (-8388608L)
#define AKT_QUAT_ONE 16384

/* ---- Input report AKT_REPORT_POSE: 62 bytes with the ID (fits one 64-byte packet) ---- */
#define AKT_POSE_OFF_ID 0        /* u8  = AKT_REPORT_POSE */
#define AKT_POSE_OFF_SEQUENCE 1  /* u16 +1 per report, wraps */
#define AKT_POSE_OFF_TIME_US 3   /* u32 device time of the sample */
#define AKT_POSE_OFF_BUTTONS 7   /* u8  AKT_BUTTON_* bits; others zero */
#define AKT_POSE_OFF_FLAGS 8     /* u8  bit i: receiver i valid; bit 3+i: out of range */
#define AKT_POSE_OFF_RECEIVERS 9 /* AKT_RECEIVER_COUNT blocks of AKT_RECEIVER_SIZE */
#define AKT_RECEIVER_SIZE 17     /* i24 x, y, z at 0, 3, 6; i16 qw, qx, qy, qz at 9..15 */
#define AKT_POSE_OFF_CRC 60      /* u16 CRC-16/CCITT-FALSE of bytes 0..59 */
#define AKT_POSE_REPORT_SIZE 62

#define AKT_BUTTON_POINTER 0x01u   /* the pointer's tip button */
#define AKT_BUTTON_SECONDARY 0x02u /* the pointer's side button */
#define AKT_BUTTON_MASK 0x03u

#define AKT_FLAG_VALID(i) ((uint8_t)(1u << (i)))
#define AKT_FLAG_OUT_OF_RANGE(i) ((uint8_t)(1u << (3u + (i))))
#define AKT_FLAG_MASK 0x3Fu

/* ---- Feature report AKT_REPORT_INFO: 30 bytes with the ID ---- */
#define AKT_INFO_OFF_PROTOCOL 1  /* u16 AKT_PROTOCOL_VERSION */
#define AKT_INFO_OFF_FIRMWARE 3  /* u16 firmware version, major << 8 | minor */
#define AKT_INFO_OFF_SERIAL 5    /* 16 bytes ASCII, NUL-padded */
#define AKT_INFO_OFF_RECEIVERS 21 /* u8 receiver count */
#define AKT_INFO_OFF_MIN_RATE 22 /* u16 Hz */
#define AKT_INFO_OFF_MAX_RATE 24 /* u16 Hz */
#define AKT_INFO_OFF_RATE 26     /* u16 Hz, the current rate */
#define AKT_INFO_OFF_RESERVED 28 /* u16 zero */
#define AKT_INFO_REPORT_SIZE 30
#define AKT_SERIAL_LENGTH 16

/* ---- Feature report AKT_REPORT_RATE: 3 bytes with the ID ---- */
#define AKT_RATE_OFF_HZ 1 /* u16 */
#define AKT_RATE_REPORT_SIZE 3
#define AKT_RATE_MIN_HZ 1u
#define AKT_RATE_MAX_HZ 1000u

/* ---- Feature report AKT_REPORT_CONFIG: 5 bytes with the ID ---- */
#define AKT_CONFIG_OFF_VERSION 1   /* u8 = AKT_CONFIG_VERSION */
#define AKT_CONFIG_OFF_FILTER 2    /* u8 0 (none) .. 3 (strong) smoothing */
#define AKT_CONFIG_OFF_HEMISPHERE 3 /* u8 0: +z, 1: -z, the working hemisphere */
#define AKT_CONFIG_OFF_DEBOUNCE 4  /* u8 button debounce, ms, 0..50 */
#define AKT_CONFIG_REPORT_SIZE 5
#define AKT_CONFIG_VERSION 1u
#define AKT_CONFIG_FILTER_MAX 3u
#define AKT_CONFIG_HEMISPHERE_MAX 1u
#define AKT_CONFIG_DEBOUNCE_MAX_MS 50u

/* The vendor-defined HID report descriptor (usage page 0xFF00). Report sizes exclude
 * the report ID byte. */
static inline const uint8_t* akt_report_descriptor(size_t* length) {
  static const uint8_t descriptor[] = {
      0x06, 0x00, 0xFF,       /* Usage Page (Vendor Defined 0xFF00) */
      0x09, 0x01,             /* Usage (0x01: 6D tracker) */
      0xA1, 0x01,             /* Collection (Application) */
      0x15, 0x00,             /*   Logical Minimum (0) */
      0x26, 0xFF, 0x00,       /*   Logical Maximum (255) */
      0x75, 0x08,             /*   Report Size (8) */
      0x85, AKT_REPORT_POSE,  /*   Report ID (1) */
      0x09, 0x02,             /*   Usage (0x02: poses) */
      0x95, AKT_POSE_REPORT_SIZE - 1, /* Report Count (61) */
      0x81, 0x02,             /*   Input (Data, Variable, Absolute) */
      0x85, AKT_REPORT_INFO,  /*   Report ID (2) */
      0x09, 0x03,             /*   Usage (0x03: info) */
      0x95, AKT_INFO_REPORT_SIZE - 1, /* Report Count (29) */
      0xB1, 0x02,             /*   Feature (Data, Variable, Absolute) */
      0x85, AKT_REPORT_RATE,  /*   Report ID (3) */
      0x09, 0x04,             /*   Usage (0x04: rate) */
      0x95, AKT_RATE_REPORT_SIZE - 1, /* Report Count (2) */
      0xB1, 0x02,             /*   Feature (Data, Variable, Absolute) */
      0x85, AKT_REPORT_CONFIG, /*  Report ID (4) */
      0x09, 0x05,             /*   Usage (0x05: configuration) */
      0x95, AKT_CONFIG_REPORT_SIZE - 1, /* Report Count (4) */
      0xB1, 0x02,             /*   Feature (Data, Variable, Absolute) */
      0xC0,                   /* End Collection */
  };
  *length = sizeof descriptor;
  return descriptor;
}

/* ---- Little-endian field access ---- */
static inline void akt_put_u16(uint8_t* p, uint16_t v) {
  p[0] = (uint8_t)(v & 0xFFu);
  p[1] = (uint8_t)(v >> 8);
}
static inline uint16_t akt_get_u16(const uint8_t* p) {
  return (uint16_t)(p[0] | (uint16_t)(p[1] << 8));
}
static inline void akt_put_u32(uint8_t* p, uint32_t v) {
  akt_put_u16(p, (uint16_t)(v & 0xFFFFu));
  akt_put_u16(p + 2, (uint16_t)(v >> 16));
}
static inline uint32_t akt_get_u32(const uint8_t* p) {
  return (uint32_t)akt_get_u16(p) | ((uint32_t)akt_get_u16(p + 2) << 16);
}
static inline void akt_put_i16(uint8_t* p, int16_t v) { akt_put_u16(p, (uint16_t)v); }
static inline int16_t akt_get_i16(const uint8_t* p) { return (int16_t)akt_get_u16(p); }
/* v must lie in [AKT_POSITION_MIN, AKT_POSITION_MAX]. */
static inline void akt_put_i24(uint8_t* p, int32_t v) {
  const uint32_t u = (uint32_t)v;
  p[0] = (uint8_t)(u & 0xFFu);
  p[1] = (uint8_t)((u >> 8) & 0xFFu);
  p[2] = (uint8_t)((u >> 16) & 0xFFu);
}
static inline int32_t akt_get_i24(const uint8_t* p) {
  const uint32_t u = (uint32_t)p[0] | ((uint32_t)p[1] << 8) | ((uint32_t)p[2] << 16);
  return (u & 0x800000u) ? (int32_t)(u | 0xFF000000u) : (int32_t)u; /* sign-extend */
}

/* CRC-16/CCITT-FALSE (poly 0x1021, init 0xFFFF, no reflection): check value 0x29B1
 * for "123456789". Bitwise, no table, so it fits the smallest MCU. */
static inline uint16_t akt_crc16(const uint8_t* data, size_t length) {
  uint16_t crc = 0xFFFFu;
  for (size_t i = 0; i < length; ++i) {
    crc = (uint16_t)(crc ^ (uint16_t)(data[i] << 8));
    for (int bit = 0; bit < 8; ++bit) {
      crc = (uint16_t)((crc & 0x8000u) ? ((unsigned)crc << 1) ^ 0x1021u : (unsigned)crc << 1);
    }
  }
  return crc;
}

#endif /* ARKIOSK_PROTOCOL_TRACKER_H */
