# What the kiosk knows of the real world: depth maps from files, from a stereo rig
# (rectified here), behind one DepthSource interface.
arkiosk_module(world KIND world
  SOURCES
    src/depth_map_io.cpp
    src/depth_source.cpp
    src/stereo_depth.cpp
    src/stereo_rig.cpp
  MODULES core
  PRIVATE_LIBS opencv_core opencv_calib3d opencv_imgproc opencv_imgcodecs)
