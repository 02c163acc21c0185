arkiosk_module(tracker KIND driver
  SOURCES
    src/clock_sync.cpp
    src/pose_history.cpp
    src/report.cpp
  MODULES core protocol)
