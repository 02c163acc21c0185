# The emulated USB tracker (needs umockdev: ARKIOSK_WITH_UMOCKDEV).
arkiosk_module(hil KIND hil
  SOURCES src/tracker_emulator.cpp
  MODULES core firmware_host protocol
  PRIVATE_LIBS PkgConfig::UMOCKDEV)
