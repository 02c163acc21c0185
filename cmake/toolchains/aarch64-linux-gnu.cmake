# Cross build for 64-bit Arm (the box's SBC) on Debian 12: Debian's cross compiler
# (g++-aarch64-linux-gnu) against a sysroot of Debian 12's arm64 packages
# (scripts/sysroot arm64 makes build/sysroot/arm64/root), and the tests run under
# qemu-user (qemu-aarch64) with that sysroot as the target's root. scripts/cross uses it.
set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_SYSTEM_PROCESSOR aarch64)
set(CMAKE_C_COMPILER aarch64-linux-gnu-gcc)
set(CMAKE_CXX_COMPILER aarch64-linux-gnu-g++)

if(NOT ARKIOSK_SYSROOT)
  get_filename_component(ARKIOSK_SYSROOT "${CMAKE_CURRENT_LIST_DIR}/../../build/sysroot/arm64/root" ABSOLUTE)
endif()
if(NOT EXISTS "${ARKIOSK_SYSROOT}/usr/lib/aarch64-linux-gnu")
  message(FATAL_ERROR "arkiosk: no arm64 sysroot at ${ARKIOSK_SYSROOT}. Make it with `scripts/sysroot arm64` "
                      "(or name another with -DARKIOSK_SYSROOT=PATH).")
endif()
set(CMAKE_SYSROOT "${ARKIOSK_SYSROOT}")
# try_compile projects see the same sysroot.
list(APPEND CMAKE_TRY_COMPILE_PLATFORM_VARIABLES ARKIOSK_SYSROOT)

# Libraries, headers and CMake packages from the sysroot only; programs (pkg-config,
# python3, glslangValidator) from this machine.
set(CMAKE_FIND_ROOT_PATH "${ARKIOSK_SYSROOT}")
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE ONLY)
set(ENV{PKG_CONFIG_SYSROOT_DIR} "${ARKIOSK_SYSROOT}")
set(ENV{PKG_CONFIG_LIBDIR} "${ARKIOSK_SYSROOT}/usr/lib/aarch64-linux-gnu/pkgconfig:${ARKIOSK_SYSROOT}/usr/share/pkgconfig")
set(ENV{PKG_CONFIG_PATH} "")
# Shared libraries that link others (libceres -> liblapack) resolve inside the sysroot.
set(CMAKE_EXE_LINKER_FLAGS_INIT "-Wl,-rpath-link,${ARKIOSK_SYSROOT}/usr/lib/aarch64-linux-gnu")
set(CMAKE_SHARED_LINKER_FLAGS_INIT "-Wl,-rpath-link,${ARKIOSK_SYSROOT}/usr/lib/aarch64-linux-gnu")

# ctest (and gtest_discover_tests) run the target's programs through qemu-user.
set(CMAKE_CROSSCOMPILING_EMULATOR qemu-aarch64 -L "${ARKIOSK_SYSROOT}")
