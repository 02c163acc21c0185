/*
 * The tracker firmware's core: report scheduling at the configured rate, feature
 * commands and report packing, behind a small HAL. Freestanding C11: no heap, no OS,
 * and no floating point or division in the report path (a Cortex-M0+ has neither an
 * FPU nor a divider). A port supplies the HAL and calls akt_tracker_poll() often.
 */
#ifndef ARKIOSK_FIRMWARE_TRACKER_H
#define ARKIOSK_FIRMWARE_TRACKER_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "arkiosk/protocol/tracker.h"

#ifdef __cplusplus
extern "C" {
#endif

#define AKT_FIRMWARE_VERSION 0x0100u /* 1.0 */

/* One receiver's sample as the sensor front end delivers it, already in wire units.
 * Positions beyond the 24-bit range are clamped and flagged out of range. */
typedef struct {
  int32_t position[3]; /* AKT_POSITION_UNIT_UM units */
  int16_t quat[4];     /* Q14 w, x, y, z */
  bool valid;          /* the sensor has a fix for this receiver */
  bool out_of_range;   /* outside the tracker's working volume */
} akt_receiver_sample;

typedef struct {
  void* context;
  /* Microseconds since any origin; wraps at 2^32. */
  uint32_t (*now_us)(void* context);
  /* Fills one sample per receiver and the button bits, for the instant it is called. */
  void (*read_sensors)(void* context, akt_receiver_sample samples[AKT_RECEIVER_COUNT],
                       uint8_t* buttons);
  /* Queues one input report on the interrupt IN endpoint; false when it is busy. */
  bool (*send_report)(void* context, const uint8_t* report, size_t length);
} akt_hal;

typedef struct {
  uint32_t reports_sent;
  uint32_t reports_missed;  /* report slots lost because poll() came too late */
  uint32_t sends_refused;   /* the endpoint was busy; the sample was dropped */
} akt_counters;

typedef struct {
  akt_hal hal;
  char serial[AKT_SERIAL_LENGTH];
  uint16_t rate_hz;
  uint32_t period_us;    /* 1e6 / rate, whole part */
  uint32_t period_rem;   /* 1e6 % rate: carried so the average rate is exact */
  uint32_t rem_acc;
  uint32_t next_due_us;
  bool scheduled;
  uint16_t sequence;
  uint8_t filter, hemisphere, debounce_ms;
  akt_counters counters;
} akt_tracker;

/* Status codes returned (negated) by the feature handlers. */
typedef enum {
  AKT_OK = 0,
  AKT_ERR_UNKNOWN_REPORT = 1, /* no such feature report ID */
  AKT_ERR_LENGTH = 2,         /* buffer too short or report of the wrong size */
  AKT_ERR_RANGE = 3,          /* a field out of its documented range */
  AKT_ERR_READ_ONLY = 4,      /* a get-only report was set */
} akt_status;

/* serial: up to AKT_SERIAL_LENGTH characters, NUL-terminated if shorter. */
void akt_tracker_init(akt_tracker* tracker, const akt_hal* hal, const char* serial,
                      uint16_t rate_hz);

/* Sends the next report when it is due. Returns true if one was sent. */
bool akt_tracker_poll(akt_tracker* tracker);

/* GET_FEATURE: writes the report (with its ID) into buffer; returns its length, or
 * -akt_status. */
int akt_tracker_get_feature(akt_tracker* tracker, uint8_t report_id, uint8_t* buffer,
                            size_t capacity);

/* SET_FEATURE: buffer holds the report with its ID. Returns AKT_OK or -akt_status;
 * a rejected report changes nothing. */
int akt_tracker_set_feature(akt_tracker* tracker, const uint8_t* buffer, size_t length);

/* Packs one pose report (AKT_POSE_REPORT_SIZE bytes) with its CRC. */
void akt_pack_pose_report(uint8_t report[AKT_POSE_REPORT_SIZE], uint16_t sequence,
                          uint32_t time_us, uint8_t buttons,
                          const akt_receiver_sample samples[AKT_RECEIVER_COUNT]);

#ifdef __cplusplus
}
#endif

#endif /* ARKIOSK_FIRMWARE_TRACKER_H */
