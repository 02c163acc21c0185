/* Prints the tracker's HID report descriptor and the report sizes the protocol header
 * declares, as JSON, for the independent check in check_report_descriptor.py. */
#include <stdio.h>

#include "arkiosk/protocol/tracker.h"

int main(void) {
  size_t length = 0;
  const uint8_t* descriptor = akt_report_descriptor(&length);
  printf("{\"descriptor\": \"");
  for (size_t i = 0; i < length; ++i) printf("%02x", descriptor[i]);
  printf("\", \"input\": {\"%u\": %u}, \"feature\": {\"%u\": %u, \"%u\": %u, \"%u\": %u}}\n",
         AKT_REPORT_POSE, AKT_POSE_REPORT_SIZE, AKT_REPORT_INFO, AKT_INFO_REPORT_SIZE,
         AKT_REPORT_RATE, AKT_RATE_REPORT_SIZE, AKT_REPORT_CONFIG, AKT_CONFIG_REPORT_SIZE);
  return 0;
}
