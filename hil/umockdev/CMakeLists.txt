# The umockdev testbed that the emulated devices of one process share (needs umockdev:
# ARKIOSK_WITH_UMOCKDEV).
arkiosk_module(hil_umockdev KIND hil
  SOURCES src/testbed.cpp
  MODULES core
  PRIVATE_LIBS PkgConfig::UMOCKDEV)
