arkiosk_module(firmware KIND firmware
  SOURCES src/tracker.c src/usb_descriptors.c
  MODULES protocol)
