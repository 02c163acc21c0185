arkiosk_module(calib KIND calib
  SOURCES src/pivot.cpp
  MODULES core)
