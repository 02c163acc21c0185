arkiosk_module(calib KIND calib
  SOURCES
    src/camera_calibration.cpp
    src/image_registration.cpp
    src/input_files.cpp
    src/pivot.cpp
    src/point_registration.cpp
    src/point_sets.cpp
    src/reprojection.cpp
    src/stored.cpp
    src/target_detection.cpp
    src/tracker_chain.cpp
  MODULES core
  PRIVATE_LIBS Ceres::ceres opencv_core opencv_calib3d opencv_imgproc opencv_imgcodecs opencv_aruco)
