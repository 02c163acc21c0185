/*
 * The Cortex-M0+ port: SysTick time, the HAL for the firmware core, and the main loop.
 *
 * What is here: time from SysTick at CPU_HZ, a single-slot buffer for the USB
 * interrupt IN endpoint, and a mailbox through which the USB stack's control-request
 * interrupt hands GET/SET_FEATURE to the main loop. What is not yet: the USB device
 * stack itself, which fills the mailbox and drains the IN slot, and the sensor front
 * end (read_sensors reports no fix). Those depend on the board.
 */
#include <stdbool.h>
#include <stdint.h>

#include "arkiosk/firmware/tracker.h"

#define CPU_HZ 48000000u
#define SYST_CSR (*(volatile uint32_t*)0xE000E010u)
#define SYST_RVR (*(volatile uint32_t*)0xE000E014u)
#define SYST_CVR (*(volatile uint32_t*)0xE000E018u)
#define TICKS_PER_MS (CPU_HZ / 1000u)
#define TICKS_PER_US (CPU_HZ / 1000000u)

void systick_handler(void);

static volatile uint32_t milliseconds;

void systick_handler(void) { milliseconds++; }

static uint32_t now_us(void* context) {
  (void)context;
  uint32_t ms, ticks;
  do { /* re-read if the millisecond ticked over in between */
    ms = milliseconds;
    ticks = SYST_CVR;
  } while (ms != milliseconds);
  return ms * 1000u + (TICKS_PER_MS - 1u - ticks) / TICKS_PER_US;
}

static void read_sensors(void* context, akt_receiver_sample samples[AKT_RECEIVER_COUNT],
                         uint8_t* buttons) {
  (void)context;
  for (unsigned r = 0; r < AKT_RECEIVER_COUNT; ++r) {
    samples[r] = (akt_receiver_sample){.quat = {AKT_QUAT_ONE, 0, 0, 0}, .valid = false};
  }
  *buttons = 0;
}

/* The USB stack takes a report from here when the host polls the IN endpoint. */
volatile uint8_t usb_in_report[AKT_POSE_REPORT_SIZE];
volatile bool usb_in_full;

/* A control request from the USB stack's interrupt, answered in the main loop. */
typedef struct {
  volatile bool pending;
  volatile bool is_set;     /* SET_FEATURE, else GET_FEATURE */
  volatile uint8_t report_id;
  volatile uint8_t length;  /* SET: bytes in data; GET: filled in with the answer */
  volatile int8_t status;   /* 0 ok, else -akt_status (the stack then STALLs) */
  volatile uint8_t data[AKT_INFO_REPORT_SIZE];
} usb_control_mailbox;
volatile usb_control_mailbox usb_control;

static bool send_report(void* context, const uint8_t* report, size_t length) {
  (void)context;
  if (usb_in_full || length != sizeof usb_in_report) return false;
  for (size_t i = 0; i < length; ++i) usb_in_report[i] = report[i];
  usb_in_full = true;
  return true;
}

static akt_tracker tracker;

static void answer_control_request(void) {
  uint8_t buffer[AKT_INFO_REPORT_SIZE];
  if (usb_control.is_set) {
    const uint8_t length = usb_control.length;
    for (uint8_t i = 0; i < length && i < sizeof buffer; ++i) buffer[i] = usb_control.data[i];
    usb_control.status = (int8_t)akt_tracker_set_feature(&tracker, buffer, length);
  } else {
    const int n = akt_tracker_get_feature(&tracker, usb_control.report_id, buffer, sizeof buffer);
    usb_control.status = (int8_t)(n < 0 ? n : 0);
    usb_control.length = (uint8_t)(n < 0 ? 0 : n);
    for (int i = 0; i < n; ++i) usb_control.data[i] = buffer[i];
  }
  usb_control.pending = false;
}

int main(void) {
  SYST_RVR = TICKS_PER_MS - 1u;
  SYST_CVR = 0;
  SYST_CSR = 7u; /* processor clock, interrupt, enable */
  const akt_hal hal = {0, now_us, read_sensors, send_report};
  akt_tracker_init(&tracker, &hal, "M0P-000000000001", 1000);
  for (;;) {
    if (usb_control.pending) answer_control_request();
    akt_tracker_poll(&tracker);
  }
}
