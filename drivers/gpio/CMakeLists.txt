# The GPIO button driver. The debouncer always builds; the libgpiod device code needs
# ARKIOSK_WITH_GPIOD (libgpiod 1.6 on Debian 12, the v1 API: src/gpiod_v1.cpp).
set(device_sources src/buttons_unavailable.cpp)
set(device_libs "")
if(ARKIOSK_WITH_GPIOD)
  set(device_sources src/buttons.cpp src/gpiod_v1.cpp)
  set(device_libs PkgConfig::GPIOD)
endif()
arkiosk_module(gpio KIND driver
  SOURCES
    src/debounce.cpp
    ${device_sources}
  MODULES core
  PRIVATE_LIBS ${device_libs})
