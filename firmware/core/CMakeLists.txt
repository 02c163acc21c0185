arkiosk_module(firmware KIND firmware
  SOURCES src/tracker.c
  MODULES protocol)
