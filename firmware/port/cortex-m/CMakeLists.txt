# The firmware image for a Cortex-M0+ (ARMv6-M: no FPU, no divider), built with Debian's
# gcc-arm-none-eabi by a custom command, so the host toolchain stays the project's.
# The build prints the image's text/data/bss sizes.
option(ARKIOSK_WITH_MCU_FIRMWARE "Build the Cortex-M0+ tracker firmware (gcc-arm-none-eabi)" ON)
if(NOT ARKIOSK_WITH_MCU_FIRMWARE)
  set_property(GLOBAL APPEND PROPERTY ARKIOSK_BACKENDS
    "ARKIOSK_WITH_MCU_FIRMWARE: OFF (switched off with -DARKIOSK_WITH_MCU_FIRMWARE=OFF) - Cortex-M0+ firmware image")
  return()
endif()

find_program(ARM_GCC arm-none-eabi-gcc)
find_program(ARM_SIZE arm-none-eabi-size)
if(NOT ARM_GCC OR NOT ARM_SIZE)
  message(FATAL_ERROR
    "arkiosk: arm-none-eabi-gcc was not found.\n"
    "  Install the Debian package 'gcc-arm-none-eabi' (scripts/setup installs it),\n"
    "  or configure with -DARKIOSK_WITH_MCU_FIRMWARE=OFF to build without the MCU image.")
endif()
set_property(GLOBAL APPEND PROPERTY ARKIOSK_BACKENDS
  "ARKIOSK_WITH_MCU_FIRMWARE: ON - Cortex-M0+ firmware image")

set(elf "${CMAKE_CURRENT_BINARY_DIR}/arkiosk-tracker-m0plus.elf")
set(sizes "${CMAKE_CURRENT_BINARY_DIR}/arkiosk-tracker-m0plus.size")
set(sources
  "${PROJECT_SOURCE_DIR}/firmware/core/src/tracker.c"
  "${PROJECT_SOURCE_DIR}/firmware/core/src/usb_descriptors.c"
  "${CMAKE_CURRENT_SOURCE_DIR}/startup.c"
  "${CMAKE_CURRENT_SOURCE_DIR}/main.c"
  "${CMAKE_CURRENT_SOURCE_DIR}/libc_min.c")
set(flags -mcpu=cortex-m0plus -mthumb -mfloat-abi=soft -std=c11 -Os -g
  -ffreestanding -ffunction-sections -fdata-sections
  -Wall -Wextra -Wpedantic -Wconversion -Wno-sign-conversion -Werror
  "-I${PROJECT_SOURCE_DIR}/firmware/protocol/include"
  "-I${PROJECT_SOURCE_DIR}/firmware/core/include")
add_custom_command(
  OUTPUT "${elf}" "${sizes}"
  COMMAND "${ARM_GCC}" ${flags} ${sources} -nostdlib
          "-T${CMAKE_CURRENT_SOURCE_DIR}/link.ld" -Wl,--gc-sections -lgcc -o "${elf}"
  COMMAND "${ARM_SIZE}" "${elf}" > "${sizes}"
  COMMAND "${CMAKE_COMMAND}" -E cat "${sizes}"
  DEPENDS ${sources} "${CMAKE_CURRENT_SOURCE_DIR}/link.ld"
          "${PROJECT_SOURCE_DIR}/firmware/protocol/include/arkiosk/protocol/tracker.h"
          "${PROJECT_SOURCE_DIR}/firmware/core/include/arkiosk/firmware/tracker.h"
  COMMENT "Cortex-M0+ tracker firmware (text/data/bss below)"
  VERBATIM)
add_custom_target(firmware_cortex_m0plus ALL DEPENDS "${elf}")
set(ARKIOSK_MCU_FIRMWARE_ELF "${elf}" CACHE INTERNAL "")
