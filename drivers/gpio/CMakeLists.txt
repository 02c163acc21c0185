# The GPIO button driver. The debouncer always builds; the libgpiod device code needs
# ARKIOSK_WITH_GPIOD, and speaks the API of the libgpiod that pkg-config reports:
# src/gpiod_v1.cpp for 1.x (Debian 12's 1.6), src/gpiod_v2.cpp for 2.x (Debian 13,
# Raspberry Pi OS trixie, Yocto). Both sit behind src/line_events.hpp.
set(device_sources src/buttons_unavailable.cpp)
set(device_libs "")
if(ARKIOSK_WITH_GPIOD)
  if(GPIOD_VERSION VERSION_GREATER_EQUAL 2.0)
    set(gpiod_api src/gpiod_v2.cpp)
  elseif(GPIOD_VERSION VERSION_GREATER_EQUAL 1.6)
    set(gpiod_api src/gpiod_v1.cpp)
  else()
    message(FATAL_ERROR "arkiosk: libgpiod ${GPIOD_VERSION} is too old: the button driver needs 1.6 or 2.x")
  endif()
  # A preset may insist on one API (asan-ubsan and box build on libgpiod 2 from the side
  # folder that scripts/side-packages unpacks): finding the other one is then an error.
  set(ARKIOSK_GPIOD_API "" CACHE STRING "the libgpiod major version this build must find (1, 2, or empty: either)")
  string(REGEX MATCH "^[0-9]+" _gpiod_major "${GPIOD_VERSION}")
  if(ARKIOSK_GPIOD_API AND NOT _gpiod_major STREQUAL ARKIOSK_GPIOD_API)
    message(FATAL_ERROR
      "arkiosk: this build is for libgpiod ${ARKIOSK_GPIOD_API}, but pkg-config found libgpiod ${GPIOD_VERSION}.\n"
      "  For libgpiod 2 on Debian 12: scripts/side-packages libgpiod-2.1 bookworm-backports libgpiod-dev libgpiod3\n"
      "  unpacks bookworm-backports' into build/side/ (nothing is installed), which the preset's PKG_CONFIG_PATH names;\n"
      "  an existing build folder keeps what pkg-config found before: configure it again with cmake --fresh.")
  endif()
  message(STATUS "arkiosk: buttons on libgpiod ${GPIOD_VERSION} (${gpiod_api})")
  set(device_sources src/buttons.cpp ${gpiod_api})
  set(device_libs PkgConfig::GPIOD)
endif()
arkiosk_module(gpio KIND driver
  SOURCES
    src/debounce.cpp
    ${device_sources}
  MODULES core
  PRIVATE_LIBS ${device_libs})
