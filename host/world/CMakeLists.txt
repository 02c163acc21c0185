# What the kiosk knows of the real world. So far: depth maps from a stereo pair.
arkiosk_module(world KIND world
  SOURCES
    src/stereo_depth.cpp
  MODULES core
  PRIVATE_LIBS opencv_core opencv_calib3d)
