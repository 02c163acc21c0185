# Finds every third-party dependency the standard way. A missing required one stops
# configuration with the Debian package that provides it. A device backend can be
# switched off explicitly with its ARKIOSK_WITH_* option; it is never dropped silently.
find_package(PkgConfig REQUIRED)

set_property(GLOBAL PROPERTY ARKIOSK_BACKENDS "")

# arkiosk_find_package(<Package> <debian-package> [find_package args...])
macro(arkiosk_find_package package debian)
  find_package(${package} ${ARGN} QUIET)
  if(NOT ${package}_FOUND)
    message(FATAL_ERROR
      "arkiosk: required dependency '${package}' was not found.\n"
      "  Install the Debian package '${debian}' (scripts/setup installs it).")
  endif()
endmacro()

# arkiosk_find_pkgconfig(<PREFIX> <pkg-config module> <debian-package> [<option>])
# Creates PkgConfig::<PREFIX>. With <option>, the module belongs to a backend that the
# option can switch off; the error says so.
function(arkiosk_find_pkgconfig prefix module debian)
  set(option "${ARGV3}")
  pkg_check_modules(${prefix} QUIET IMPORTED_TARGET GLOBAL ${module})
  if(NOT ${prefix}_FOUND)
    if(option)
      set(hint "  or configure with -D${option}=OFF to build without this backend.")
    else()
      set(hint "  (this dependency is not optional).")
    endif()
    message(FATAL_ERROR
      "arkiosk: required pkg-config module '${module}' was not found.\n"
      "  Install the Debian package '${debian}' (scripts/setup installs it),\n${hint}")
  endif()
  set(${prefix}_VERSION "${${prefix}_VERSION}" PARENT_SCOPE)
endfunction()

# arkiosk_backend(<option> <description> <PREFIX module debian>...)
function(arkiosk_backend option description)
  option(${option} "${description}" ON)
  if(${option})
    set(args ${ARGN})
    while(args)
      list(POP_FRONT args prefix module debian)
      arkiosk_find_pkgconfig(${prefix} ${module} ${debian} ${option})
      set(${prefix}_VERSION "${${prefix}_VERSION}" PARENT_SCOPE)  # e.g. GPIOD_VERSION picks the API
    endwhile()
    set(state "ON")
  else()
    set(state "OFF (switched off with -D${option}=OFF)")
  endif()
  set_property(GLOBAL APPEND PROPERTY ARKIOSK_BACKENDS "${option}: ${state} - ${description}")
endfunction()

function(arkiosk_print_backend_summary)
  get_property(lines GLOBAL PROPERTY ARKIOSK_BACKENDS)
  message(STATUS "arkiosk backends:")
  foreach(line IN LISTS lines)
    message(STATUS "  ${line}")
  endforeach()
endfunction()

# --- libraries every build needs ------------------------------------------
arkiosk_find_package(Eigen3 libeigen3-dev 3.4 NO_MODULE)
arkiosk_find_package(tl-expected libexpected-dev)
arkiosk_find_package(tomlplusplus libtomlplusplus-dev 3)
arkiosk_find_package(nlohmann_json nlohmann-json3-dev 3.10)
arkiosk_find_package(spdlog libspdlog-dev 1.10)
arkiosk_find_package(CLI11 libcli11-dev 2)
arkiosk_find_package(OpenCV libopencv-dev 4 COMPONENTS core imgproc calib3d imgcodecs videoio objdetect aruco)
arkiosk_find_package(Ceres libceres-dev 2)
arkiosk_find_package(tinyobjloader libtinyobjloader-dev)
arkiosk_find_package(TinyGLTF libtinygltf-dev)
if(NOT TARGET TinyGLTF::TinyGLTF AND TARGET tinygltf::tinygltf)
  add_library(TinyGLTF::TinyGLTF ALIAS tinygltf::tinygltf)  # upstream's name (the Yocto recipe); Debian renames it
endif()
arkiosk_find_package(meshoptimizer libmeshoptimizer-dev)
arkiosk_find_package(fcl libfcl-dev 0.7 CONFIG)
arkiosk_find_pkgconfig(EGL egl libegl-dev)
arkiosk_find_pkgconfig(GLESV2 glesv2 libgles-dev)
if(ARKIOSK_BUILD_TESTS)
  arkiosk_find_package(GTest libgtest-dev)
  if(NOT TARGET GTest::gmock)
    message(FATAL_ERROR "arkiosk: GoogleMock was not found. Install the Debian package 'libgmock-dev'.")
  endif()
endif()
if(ARKIOSK_BUILD_BENCH)
  arkiosk_find_package(benchmark libbenchmark-dev)
endif()

# --- device backends, each can be switched off --------------------------------
arkiosk_backend(ARKIOSK_WITH_LIBCAMERA "libcamera camera source"
  LIBCAMERA libcamera libcamera-dev)
arkiosk_backend(ARKIOSK_WITH_HIDAPI "USB HID tracker driver (hidapi hidraw, libusb)"
  HIDAPI hidapi-hidraw libhidapi-dev
  LIBUSB libusb-1.0 libusb-1.0-0-dev)
arkiosk_backend(ARKIOSK_WITH_GPIOD "GPIO button driver (libgpiod)"
  GPIOD libgpiod libgpiod-dev)
arkiosk_backend(ARKIOSK_WITH_KMS "DRM/KMS display output (GBM, libdrm)"
  GBM gbm libgbm-dev
  DRM libdrm libdrm-dev)
arkiosk_backend(ARKIOSK_WITH_GLFW "windowed display output for development (GLFW)"
  GLFW glfw3 libglfw3-dev)
arkiosk_backend(ARKIOSK_WITH_UMOCKDEV "emulated USB/GPIO devices for hil/ (umockdev)"
  UMOCKDEV umockdev-1.0 libumockdev-dev)
