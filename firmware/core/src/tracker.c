#include "arkiosk/firmware/tracker.h"

/* Sets the rate; the one division per change happens here, outside the report path. */
static void set_rate(akt_tracker* t, uint16_t rate_hz) {
  t->rate_hz = rate_hz;
  t->period_us = 1000000u / rate_hz;
  t->period_rem = 1000000u % rate_hz;
  t->rem_acc = 0;
  t->scheduled = false; /* the next poll starts a fresh schedule */
}

void akt_tracker_init(akt_tracker* t, const akt_hal* hal, const char* serial,
                      uint16_t rate_hz) {
  *t = (akt_tracker){0};
  t->hal = *hal;
  for (size_t i = 0; i < AKT_SERIAL_LENGTH && serial[i] != '\0'; ++i) t->serial[i] = serial[i];
  if (rate_hz < AKT_RATE_MIN_HZ || rate_hz > AKT_RATE_MAX_HZ) rate_hz = 100;
  set_rate(t, rate_hz);
}

/* Wrap-safe "a is at or after b" for 32-bit microsecond clocks. */
static bool at_or_after(uint32_t a, uint32_t b) { return (int32_t)(a - b) >= 0; }

static void advance_schedule(akt_tracker* t) {
  t->next_due_us += t->period_us;
  t->rem_acc += t->period_rem;
  if (t->rem_acc >= t->rate_hz) {
    t->rem_acc -= t->rate_hz;
    t->next_due_us += 1;
  }
}

static int32_t clamp_position(int32_t v, bool* clamped) {
  if (v > AKT_POSITION_MAX) {
    *clamped = true;
    return AKT_POSITION_MAX;
  }
  if (v < AKT_POSITION_MIN) {
    *clamped = true;
    return AKT_POSITION_MIN;
  }
  return v;
}

void akt_pack_pose_report(uint8_t report[AKT_POSE_REPORT_SIZE], uint16_t sequence,
                          uint32_t time_us, uint8_t buttons,
                          const akt_receiver_sample samples[AKT_RECEIVER_COUNT]) {
  uint8_t flags = 0;
  report[AKT_POSE_OFF_ID] = AKT_REPORT_POSE;
  akt_put_u16(report + AKT_POSE_OFF_SEQUENCE, sequence);
  akt_put_u32(report + AKT_POSE_OFF_TIME_US, time_us);
  report[AKT_POSE_OFF_BUTTONS] = (uint8_t)(buttons & AKT_BUTTON_MASK);
  for (unsigned r = 0; r < AKT_RECEIVER_COUNT; ++r) {
    uint8_t* block = report + AKT_POSE_OFF_RECEIVERS + r * AKT_RECEIVER_SIZE;
    const akt_receiver_sample* s = &samples[r];
    bool clamped = false;
    for (unsigned axis = 0; axis < 3; ++axis) {
      akt_put_i24(block + 3 * axis, clamp_position(s->position[axis], &clamped));
    }
    for (unsigned c = 0; c < 4; ++c) akt_put_i16(block + 9 + 2 * c, s->quat[c]);
    if (s->valid) flags |= AKT_FLAG_VALID(r);
    if (s->out_of_range || clamped) flags |= AKT_FLAG_OUT_OF_RANGE(r);
  }
  report[AKT_POSE_OFF_FLAGS] = flags;
  akt_put_u16(report + AKT_POSE_OFF_CRC, akt_crc16(report, AKT_POSE_OFF_CRC));
}

bool akt_tracker_poll(akt_tracker* t) {
  const uint32_t now = t->hal.now_us(t->hal.context);
  if (!t->scheduled) {
    t->next_due_us = now;
    t->scheduled = true;
  }
  if (!at_or_after(now, t->next_due_us)) return false;
  /* More than one period late: those slots are gone. Count them and send one fresh
   * sample now rather than a burst of stale ones. After a long stall (64 slots) start
   * a new schedule instead of walking through every lost slot. */
  unsigned lost = 0;
  while (at_or_after(now, t->next_due_us + t->period_us) && lost < 64) {
    advance_schedule(t);
    ++lost;
  }
  t->counters.reports_missed += lost;
  if (lost == 64) t->next_due_us = now;
  advance_schedule(t);

  akt_receiver_sample samples[AKT_RECEIVER_COUNT];
  uint8_t buttons = 0;
  t->hal.read_sensors(t->hal.context, samples, &buttons);
  uint8_t report[AKT_POSE_REPORT_SIZE];
  akt_pack_pose_report(report, t->sequence, now, buttons, samples);
  t->sequence++; /* a refused send still uses its number: the host sees the gap */
  if (!t->hal.send_report(t->hal.context, report, sizeof report)) {
    t->counters.sends_refused++;
    return false;
  }
  t->counters.reports_sent++;
  return true;
}

int akt_tracker_get_feature(akt_tracker* t, uint8_t report_id, uint8_t* buffer,
                            size_t capacity) {
  size_t size = 0;
  switch (report_id) {
    case AKT_REPORT_INFO: size = AKT_INFO_REPORT_SIZE; break;
    case AKT_REPORT_RATE: size = AKT_RATE_REPORT_SIZE; break;
    case AKT_REPORT_CONFIG: size = AKT_CONFIG_REPORT_SIZE; break;
    default: return -AKT_ERR_UNKNOWN_REPORT;
  }
  if (capacity < size) return -AKT_ERR_LENGTH;
  for (size_t i = 0; i < size; ++i) buffer[i] = 0;
  buffer[0] = report_id;
  switch (report_id) {
    case AKT_REPORT_INFO:
      akt_put_u16(buffer + AKT_INFO_OFF_PROTOCOL, AKT_PROTOCOL_VERSION);
      akt_put_u16(buffer + AKT_INFO_OFF_FIRMWARE, AKT_FIRMWARE_VERSION);
      for (size_t i = 0; i < AKT_SERIAL_LENGTH; ++i)
        buffer[AKT_INFO_OFF_SERIAL + i] = (uint8_t)t->serial[i];
      buffer[AKT_INFO_OFF_RECEIVERS] = AKT_RECEIVER_COUNT;
      akt_put_u16(buffer + AKT_INFO_OFF_MIN_RATE, AKT_RATE_MIN_HZ);
      akt_put_u16(buffer + AKT_INFO_OFF_MAX_RATE, AKT_RATE_MAX_HZ);
      akt_put_u16(buffer + AKT_INFO_OFF_RATE, t->rate_hz);
      break;
    case AKT_REPORT_RATE: akt_put_u16(buffer + AKT_RATE_OFF_HZ, t->rate_hz); break;
    default:
      buffer[AKT_CONFIG_OFF_VERSION] = AKT_CONFIG_VERSION;
      buffer[AKT_CONFIG_OFF_FILTER] = t->filter;
      buffer[AKT_CONFIG_OFF_HEMISPHERE] = t->hemisphere;
      buffer[AKT_CONFIG_OFF_DEBOUNCE] = t->debounce_ms;
      break;
  }
  return (int)size;
}

int akt_tracker_set_feature(akt_tracker* t, const uint8_t* buffer, size_t length) {
  if (length < 1) return -AKT_ERR_LENGTH;
  switch (buffer[0]) {
    case AKT_REPORT_INFO: return -AKT_ERR_READ_ONLY;
    case AKT_REPORT_RATE: {
      if (length != AKT_RATE_REPORT_SIZE) return -AKT_ERR_LENGTH;
      const uint16_t rate = akt_get_u16(buffer + AKT_RATE_OFF_HZ);
      if (rate < AKT_RATE_MIN_HZ || rate > AKT_RATE_MAX_HZ) return -AKT_ERR_RANGE;
      set_rate(t, rate);
      return AKT_OK;
    }
    case AKT_REPORT_CONFIG:
      if (length != AKT_CONFIG_REPORT_SIZE) return -AKT_ERR_LENGTH;
      if (buffer[AKT_CONFIG_OFF_VERSION] != AKT_CONFIG_VERSION ||
          buffer[AKT_CONFIG_OFF_FILTER] > AKT_CONFIG_FILTER_MAX ||
          buffer[AKT_CONFIG_OFF_HEMISPHERE] > AKT_CONFIG_HEMISPHERE_MAX ||
          buffer[AKT_CONFIG_OFF_DEBOUNCE] > AKT_CONFIG_DEBOUNCE_MAX_MS) {
        return -AKT_ERR_RANGE;
      }
      t->filter = buffer[AKT_CONFIG_OFF_FILTER];
      t->hemisphere = buffer[AKT_CONFIG_OFF_HEMISPHERE];
      t->debounce_ms = buffer[AKT_CONFIG_OFF_DEBOUNCE];
      return AKT_OK;
    default: return -AKT_ERR_UNKNOWN_REPORT;
  }
}
