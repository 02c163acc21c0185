/*
 * The firmware core's host port, which the emulated tracker (hil/) runs: the device
 * clock, on CLOCK_MONOTONIC with an adjustable drift (to emulate a crystal that runs
 * fast or slow). The emulator supplies the other HAL functions and the poll loop.
 */
#ifndef ARKIOSK_FIRMWARE_HOST_PORT_H
#define ARKIOSK_FIRMWARE_HOST_PORT_H

#include <stdint.h>

#include "arkiosk/firmware/tracker.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
  int64_t origin_ns;  /* CLOCK_MONOTONIC at device "power on" */
  int32_t drift_ppm;  /* the device clock runs this many ppm fast (negative: slow) */
} akt_host_clock;

void akt_host_clock_init(akt_host_clock* clock, int32_t drift_ppm);
/* HAL now_us: microseconds since power on, wrapping at 2^32. context: akt_host_clock*. */
uint32_t akt_host_now_us(void* context);

#ifdef __cplusplus
}
#endif

#endif /* ARKIOSK_FIRMWARE_HOST_PORT_H */
