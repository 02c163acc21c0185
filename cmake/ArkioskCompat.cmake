# The compatibility matrix: the device drivers compile, with the project's warnings as
# errors, against the headers of other releases' libcamera and libgpiod, unpacked side by
# side into build/side/ by scripts/side-packages (scripts/test does it; nothing is
# installed). Nothing links or runs: what this checks is each release's API. docs/compat.md
# has the table and what differs. ARKIOSK_COMPAT_MATRIX is on in the ci preset.
option(ARKIOSK_COMPAT_MATRIX "compile the drivers against other releases' libcamera and libgpiod headers" OFF)

# The side folders and the Debian suite and packages each is from: scripts/side-packages.txt,
# the list scripts/side-packages --all unpacks.
file(STRINGS "${PROJECT_SOURCE_DIR}/scripts/side-packages.txt" _side_lines REGEX "^lib(camera|gpiod)-")

# arkiosk_compat_check(<side folder> <suite> <package> <source> <module> <header subdir>)
# One object library: <source> compiled as <module>'s own, but with the side folder's
# headers in place of the system's.
function(arkiosk_compat_check side suite package source module subdir)
  set(root "${PROJECT_SOURCE_DIR}/build/side/${side}/root/usr/include${subdir}")
  if(NOT EXISTS "${root}")
    message(FATAL_ERROR
      "arkiosk: ARKIOSK_COMPAT_MATRIX needs ${suite}'s ${package} in build/side/${side}:\n"
      "  scripts/side-packages ${side} ${suite} ${package}\n"
      "  (scripts/test does it), or configure with -DARKIOSK_COMPAT_MATRIX=OFF.")
  endif()
  string(MAKE_C_IDENTIFIER "compat_${side}" target)
  add_library(${target} OBJECT "${source}")
  target_include_directories(${target} SYSTEM PRIVATE "${root}")
  target_include_directories(${target} PRIVATE
    "${PROJECT_SOURCE_DIR}/drivers/${module}/include" "${PROJECT_SOURCE_DIR}/drivers/${module}/src")
  target_compile_definitions(${target} PRIVATE $<TARGET_PROPERTY:arkiosk_${module},COMPILE_DEFINITIONS>)
  target_link_libraries(${target} PRIVATE arkiosk::core opencv_core arkiosk_project_options)
  set_property(GLOBAL APPEND PROPERTY ARKIOSK_COMPAT_TARGETS ${target})
endfunction()

if(ARKIOSK_COMPAT_MATRIX)
  foreach(line IN LISTS _side_lines)
    string(REGEX REPLACE "[ \t]+" ";" fields "${line}")
    list(GET fields 0 side)
    list(GET fields 1 suite)
    list(GET fields 2 package)
    if(side MATCHES "^libcamera-")
      arkiosk_compat_check(${side} ${suite} ${package}
        "${PROJECT_SOURCE_DIR}/drivers/camera/src/libcamera_source.cpp" camera "/libcamera")
    elseif(side MATCHES "^libgpiod-2")
      arkiosk_compat_check(${side} ${suite} ${package} "${PROJECT_SOURCE_DIR}/drivers/gpio/src/gpiod_v2.cpp" gpio "")
    endif()
  endforeach()
  # The system's own versions are the builds themselves: libcamera 0.0.3 in every build
  # with the libcamera backend, libgpiod 1.6.3 in ci and tsan, 2.1.3 in asan-ubsan and box.
  get_property(_compat GLOBAL PROPERTY ARKIOSK_COMPAT_TARGETS)
  message(STATUS "arkiosk: compatibility matrix: ${_compat}")
endif()
