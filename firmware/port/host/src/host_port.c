#define _POSIX_C_SOURCE 200809L
#include "arkiosk/firmware_host/host_port.h"

#include <time.h>

static int64_t monotonic_ns(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (int64_t)ts.tv_sec * 1000000000 + ts.tv_nsec;
}

void akt_host_clock_init(akt_host_clock* clock, int32_t drift_ppm) {
  clock->origin_ns = monotonic_ns();
  clock->drift_ppm = drift_ppm;
}

uint32_t akt_host_now_us(void* context) {
  const akt_host_clock* clock = context;
  const int64_t elapsed_ns = monotonic_ns() - clock->origin_ns;
  const int64_t device_ns = elapsed_ns + elapsed_ns / 1000000 * clock->drift_ppm;
  return (uint32_t)(device_ns / 1000);
}
