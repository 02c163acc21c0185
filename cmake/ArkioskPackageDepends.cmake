# Run by cpack (CPACK_PROJECT_CONFIG_FILE, cmake/ArkioskPackage.cmake): the package's
# Depends from dpkg-shlibdeps on the built program, as debhelper's ${shlibs:Depends}.
# Natively it reads this machine's dpkg database (the libraries' symbols files). For a
# cross build it finds the libraries in the sysroot, and takes their packages and
# versions from the shlibs file scripts/sysroot wrote from those packages.
if(NOT CPACK_GENERATOR STREQUAL "DEB")
  return()
endif()
set(_work "${CPACK_TOPLEVEL_DIRECTORY}/shlibdeps")
file(REMOVE_RECURSE "${_work}")
file(MAKE_DIRECTORY "${_work}/debian")
file(WRITE "${_work}/debian/control" "Source: arkiosk\n\nPackage: arkiosk\nArchitecture: any\n")
set(_args -O -xarkiosk)
if(ARKIOSK_DEB_SYSROOT)
  get_filename_component(_sysroot_dir "${ARKIOSK_DEB_SYSROOT}" DIRECTORY)
  if(NOT EXISTS "${_sysroot_dir}/shlibs")
    message(FATAL_ERROR "arkiosk: ${_sysroot_dir}/shlibs is missing: make the sysroot again with scripts/sysroot")
  endif()
  file(GLOB _libdirs "${ARKIOSK_DEB_SYSROOT}/usr/lib/*-linux-gnu*")
  foreach(_dir IN LISTS _libdirs)
    list(APPEND _args "-l${_dir}")
  endforeach()
  list(APPEND _args "-L${_sysroot_dir}/shlibs")
endif()
execute_process(COMMAND dpkg-shlibdeps ${_args} "${ARKIOSK_DEB_BINARY}"
                WORKING_DIRECTORY "${_work}" OUTPUT_VARIABLE _out ERROR_VARIABLE _err RESULT_VARIABLE _rc
                OUTPUT_STRIP_TRAILING_WHITESPACE)
if(NOT _rc EQUAL 0 OR NOT _out MATCHES "^shlibs:Depends=")
  message(FATAL_ERROR "arkiosk: dpkg-shlibdeps found no dependencies for ${ARKIOSK_DEB_BINARY}:\n${_err}${_out}")
endif()
string(REGEX REPLACE "^shlibs:Depends=" "" _shlibs "${_out}")
set(CPACK_DEBIAN_PACKAGE_DEPENDS "${_shlibs}, ${ARKIOSK_DEB_EXTRA_DEPENDS}")
message(STATUS "arkiosk: Depends: ${CPACK_DEBIAN_PACKAGE_DEPENDS}")
