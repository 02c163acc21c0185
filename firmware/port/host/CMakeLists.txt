# The port that the emulated tracker runs on the host (hil/).
arkiosk_module(firmware_host KIND firmware
  SOURCES src/host_port.c
  MODULES firmware)
