# The Debian package of the box build (CPack's DEB generator): arkiosk_VERSION_ARCH.deb
# for Debian 12 and Raspberry Pi OS bookworm, amd64 natively and arm64 from the cross
# build. It carries the program, the configuration (a conffile), the scenes and the
# deployment notes under /usr/share/arkiosk, the systemd unit and the udev rules; its
# postinst (cmake/debian) makes the service user. The dependencies on shared libraries
# are dpkg-shlibdeps' (cmake/ArkioskPackageDepends.cmake, run by cpack). scripts/package
# builds and checks it (docs/packaging.md).
include(GNUInstallDirs)
set(ARKIOSK_DEBIAN_DIR "${PROJECT_SOURCE_DIR}/cmake/debian")

# The unit and the rules, from the Yocto layer's files (one copy of each), where Debian 12
# keeps them. The Yocto recipe installs them its own way, so only a package build asks.
option(ARKIOSK_INSTALL_SYSTEM_FILES "install the systemd unit and udev rules (the Debian package)" OFF)
if(ARKIOSK_INSTALL_SYSTEM_FILES)
  install(FILES "${PROJECT_SOURCE_DIR}/meta-layer/recipes-arkiosk/arkiosk/files/arkiosk.service"
          DESTINATION /lib/systemd/system)
  install(FILES "${PROJECT_SOURCE_DIR}/meta-layer/recipes-arkiosk/arkiosk-udev-rules/files/70-arkiosk.rules"
          DESTINATION /lib/udev/rules.d)
endif()

# Debian's copyright file (machine-readable format) from LICENSE, and the changelog.
file(READ "${PROJECT_SOURCE_DIR}/LICENSE" _license)
string(REGEX REPLACE "^MIT License\n\n(Copyright [^\n]*)\n\n" "" _license_body "${_license}")
string(REGEX MATCH "Copyright \\(c\\) ([^\n]*)" _ "${_license}")
set(_holder "${CMAKE_MATCH_1}")
string(REGEX REPLACE "\n\n" "\n.\n" _license_body "${_license_body}")
string(REGEX REPLACE "\n$" "" _license_body "${_license_body}")
string(REGEX REPLACE "\n" "\n " _license_body "${_license_body}")
set(_doc "${CMAKE_BINARY_DIR}/debian-doc")
file(WRITE "${_doc}/copyright"
  "Format: https://www.debian.org/doc/packaging-manuals/copyright-format/1.0/\n"
  "Upstream-Name: arkiosk\n\n"
  "Files: *\nCopyright: ${_holder}\nLicense: Expat\n ${_license_body}\n")
execute_process(COMMAND gzip -9n -c "${ARKIOSK_DEBIAN_DIR}/changelog"
                OUTPUT_FILE "${_doc}/changelog.gz" RESULT_VARIABLE _gzip)
if(NOT _gzip EQUAL 0)
  message(FATAL_ERROR "arkiosk: gzip failed on ${ARKIOSK_DEBIAN_DIR}/changelog")
endif()
install(FILES "${_doc}/copyright" "${_doc}/changelog.gz" DESTINATION ${CMAKE_INSTALL_DATADIR}/doc/arkiosk)

# Debian's name for the target's architecture.
if(CMAKE_SYSTEM_PROCESSOR MATCHES "^(aarch64|arm64)$")
  set(_deb_arch arm64)
elseif(CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64|amd64)$")
  set(_deb_arch amd64)
else()
  set(_deb_arch "${CMAKE_SYSTEM_PROCESSOR}")
endif()

set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME arkiosk)
set(CPACK_PACKAGE_VERSION "${PROJECT_VERSION}")
set(CPACK_PACKAGE_CONTACT "arkiosk maintainers <maintainers@users.noreply.arkiosk.example>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "augmented-reality kiosk appliance (a modern ECRC Grasp)")
set(CPACK_PACKAGE_DESCRIPTION "Live video and registered virtual objects composited on the display (DRM/KMS)
or as a keyed signal, with real objects occluding virtual ones, virtual objects
colliding with the real world and falling under gravity, a 6D USB HID tracker,
and camera, pointer and registration calibration from four GPIO buttons.")
set(CPACK_DEBIAN_PACKAGE_SECTION graphics)
set(CPACK_DEBIAN_PACKAGE_PRIORITY optional)
set(CPACK_DEBIAN_PACKAGE_HOMEPAGE "https://github.com/arkiosk/arkiosk")
set(CPACK_DEBIAN_PACKAGE_ARCHITECTURE "${_deb_arch}")
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_SET_DESTDIR ON)  # /etc, /lib/systemd and /lib/udev are absolute
set(CPACK_STRIP_FILES ON)
set(CPACK_DEBIAN_PACKAGE_CONTROL_EXTRA
    "${ARKIOSK_DEBIAN_DIR}/postinst;${ARKIOSK_DEBIAN_DIR}/prerm;${ARKIOSK_DEBIAN_DIR}/postrm;${ARKIOSK_DEBIAN_DIR}/conffiles")
set(CPACK_DEBIAN_PACKAGE_CONTROL_STRICT_PERMISSION ON)
# Beside the shared libraries: the overlay's font, and adduser for the postinst.
set(ARKIOSK_DEB_EXTRA_DEPENDS "adduser, fonts-dejavu-core")
# For the cross build: the sysroot whose libraries dpkg-shlibdeps resolves, and the
# shlibs file scripts/sysroot collected from its packages.
set(ARKIOSK_DEB_SYSROOT "${CMAKE_SYSROOT}")
set(ARKIOSK_DEB_BINARY "$<TARGET_FILE:arkiosk>")
set(CPACK_PROJECT_CONFIG_FILE "${CMAKE_BINARY_DIR}/ArkioskPackageConfig.cmake")
file(GENERATE OUTPUT "${CPACK_PROJECT_CONFIG_FILE}" CONTENT
"set(ARKIOSK_DEB_BINARY \"${ARKIOSK_DEB_BINARY}\")
set(ARKIOSK_DEB_SYSROOT \"${ARKIOSK_DEB_SYSROOT}\")
set(ARKIOSK_DEB_EXTRA_DEPENDS \"${ARKIOSK_DEB_EXTRA_DEPENDS}\")
include(\"${PROJECT_SOURCE_DIR}/cmake/ArkioskPackageDepends.cmake\")
")
include(CPack)
