# The VM stage (hil/vm/README.md): tests that run inside one boot of Debian 12's own
# kernel in qemu, under the kernel's USB, HID, UVC, gpiolib and DRM drivers. The boot is
# ctest's fixture, hil_vm_boot: it runs the whole plan (build/<preset>/vm/plan.txt) in
# the guest; then each test's entry, hil_vm.NAME, prints the log its guest run left and
# exits with its status, so each passes, fails or skips (77) on its own in ctest's summary.
# `ctest -R '^hil_vm\.NAME$'` brings the boot in with it.
if(CMAKE_CROSSCOMPILING OR NOT CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64")
  return()
endif()
set(_vm_dir "${CMAKE_BINARY_DIR}/vm")
set(_vm_plan_1 "")
set(_vm_plan_2 "")
set(_vm_seconds_1 60)  # each boot and power-off, with room
set(_vm_seconds_2 60)

# arkiosk_vm_test(NAME TIMEOUT_S [BOOT 2] COMMAND... [HOST_CHECK CHECK...]): COMMAND runs
# in the guest under bash -c, with ARKIOSK_VM_RESULTS (a writable folder) and
# ARKIOSK_VM_KERNEL_MODULES (modprobe -d); CHECK, if given, on the host after it passed.
# BOOT 2 puts it in the second boot, which starts once the first has timed the kernel
# (hil/vm/stage).
macro(arkiosk_vm_test name timeout)
  cmake_parse_arguments(_vm "" "BOOT" "HOST_CHECK" ${ARGN})
  if(NOT _vm_BOOT)
    set(_vm_BOOT 1)
  endif()
  string(JOIN " " _vm_command ${_vm_UNPARSED_ARGUMENTS})
  string(APPEND _vm_plan_${_vm_BOOT} "${name} ${timeout} ${_vm_command}\n")
  math(EXPR _vm_seconds_${_vm_BOOT} "${_vm_seconds_${_vm_BOOT}} + ${timeout}")
  set(_vm_check "")
  if(_vm_HOST_CHECK)
    set(_vm_check -- ${_vm_HOST_CHECK})
  endif()
  add_test(NAME hil_vm.${name}
    COMMAND bash "${PROJECT_SOURCE_DIR}/hil/vm/result" "${_vm_dir}/results-${_vm_BOOT}" ${name} ${_vm_check})
  set_tests_properties(hil_vm.${name} PROPERTIES FIXTURES_REQUIRED hil_vm SKIP_RETURN_CODE 77
    TIMEOUT 120 LABELS vm)  # a host check renders or reads pictures: 10-20 s
endmacro()

set(_vm_tests "${PROJECT_SOURCE_DIR}/hil/vm/tests")
# The guest's kernel is Debian's and its drivers load: the ground the device tests stand on.
arkiosk_vm_test(kernel_drivers 60 bash "${_vm_tests}/kernel_drivers.sh")
# The tracker on the kernel's USB stack (arkiosk-usbip into vhci_hcd, usbhid, hidraw):
# enumeration and the handshake; 10 s at 1 kHz, loss by sequence number and latency;
# a stalling, a malformed and a broken-descriptor device.
if(ARKIOSK_WITH_HIDAPI AND TARGET arkiosk-usbip)
  arkiosk_vm_test(tracker_enumeration 120 bash "${_vm_tests}/tracker_enumeration.sh" $<TARGET_FILE:arkiosk>
                  $<TARGET_FILE:arkiosk-usbip>)
  arkiosk_vm_test(tracker_stream 120 bash "${_vm_tests}/tracker_stream.sh" $<TARGET_FILE:arkiosk>
                  $<TARGET_FILE:arkiosk-usbip> 10)
  arkiosk_vm_test(tracker_faults 180 bash "${_vm_tests}/tracker_faults.sh" $<TARGET_FILE:arkiosk>
                  $<TARGET_FILE:arkiosk-usbip>)
  # 20 unplug/replug cycles under the real `arkiosk run`: its events in the guest, its
  # screen (each frame's band, OCR of two frames) on the host. 98-125 s here; the limit
  # leaves room for a machine half as fast.
  arkiosk_vm_test(tracker_replug 360 bash "${_vm_tests}/tracker_replug.sh" $<TARGET_FILE:arkiosk>
                  $<TARGET_FILE:arkiosk-usbip> 20
                  HOST_CHECK bash "${_vm_tests}/tracker_replug_screens.sh" "${_vm_dir}/results-1/tracker_replug")
endif()

# The buttons through the kernel's gpiolib: an emulated CP2112 bound by hid-cp2112 (its
# gpiochip polled every ~44 ms), the real `arkiosk run` reading it through libgpiod and
# walking the pointer-calibration flow of its menu by it, with the tracker on USB/IP too;
# then killed with OK held and started again (a button held through a restart).
if(ARKIOSK_WITH_HIDAPI AND ARKIOSK_WITH_GPIOD AND TARGET arkiosk-usbip)
  arkiosk_vm_test(buttons_cp2112 420 BOOT 2 bash "${_vm_tests}/buttons_cp2112.sh" $<TARGET_FILE:arkiosk>
                  $<TARGET_FILE:arkiosk-usbip> "${PROJECT_SOURCE_DIR}/hil/trajectories/pivot-calibration.json")
endif()
# The KMS display on bochs-drm (qemu's -vga std) and Mesa's kms_swrast: mode selection,
# atomic commits, SIGTERM giving the console its CRTC back, from the kernel's atomic
# state; `render show` and `arkiosk run --display kms` on the virtual monitor (qemu's
# screendump), compared on the host with the headless render of the same frames. 110 s here.
if(ARKIOSK_WITH_KMS)
  arkiosk_vm_test(display_kms 300 BOOT 2 bash "${_vm_tests}/display_kms.sh" $<TARGET_FILE:arkiosk>
                  HOST_CHECK bash "${_vm_tests}/display_kms_screens.sh" "${_vm_dir}/results-2/display_kms"
                  $<TARGET_FILE:arkiosk>)
endif()

# A USB webcam on the kernel's UVC stack: an emulated UVC 1.1 camera bound by uvcvideo
# and found by libcamera's UVC pipeline handler, streaming the emulated world's table
# frame (made on the host by hil_vm_inputs): grabs in YUYV and MJPEG at both sizes,
# compared on the host with what was sent; the real `arkiosk run` on it (the tracker and
# the buttons on USB/IP too), its keyed Fig. 5.1 checked against the scene's truth; the
# camera unplugged mid-stream and back. The run is the ci-gpiod2 build's program
# (scripts/test builds it before the ci build's tests): its buttons on libgpiod 2.
if(ARKIOSK_WITH_LIBCAMERA AND ARKIOSK_WITH_HIDAPI AND ARKIOSK_WITH_GPIOD AND TARGET arkiosk-usbip
   AND TARGET arkiosk-emulate)
  arkiosk_vm_test(camera_uvc 300 bash "${_vm_tests}/camera_uvc.sh" $<TARGET_FILE:arkiosk>
                  $<TARGET_FILE:arkiosk-usbip> "${_vm_dir}/inputs/table-world.png"
                  "${PROJECT_SOURCE_DIR}/hil/trajectories/pivot-calibration.json"
                  "${PROJECT_SOURCE_DIR}/build/side/udev-252/root"
                  "${PROJECT_SOURCE_DIR}/build/ci-gpiod2/host/app/arkiosk"
                  HOST_CHECK bash "${_vm_tests}/camera_uvc_frames.sh" "${_vm_dir}/results-1/camera_uvc")
  set(_vm_world_frame $<TARGET_FILE:arkiosk-emulate> --camera table -- $<TARGET_FILE:arkiosk> camera grab
      --source emulated --skip 2 --out "${_vm_dir}/inputs/table-world.png")
  # The webcam's YUYV on virtio-gpu (the second boot's second head), drawn with no copy:
  # the camera fills the card's own buffers and the renderer imports them; the camera's
  # own buffers, which virtio-gpu cannot import, are uploaded instead. Both screens
  # against the headless render over the frame the camera sent.
  if(ARKIOSK_WITH_KMS)
    arkiosk_vm_test(camera_zero_copy 240 BOOT 2 bash "${_vm_tests}/camera_zero_copy.sh" $<TARGET_FILE:arkiosk>
                    $<TARGET_FILE:arkiosk-usbip> "${_vm_dir}/inputs/table-world.png"
                    "${PROJECT_SOURCE_DIR}/build/side/udev-252/root"
                    HOST_CHECK bash "${_vm_tests}/camera_zero_copy_screens.sh" "${_vm_dir}/results-2/camera_zero_copy"
                    $<TARGET_FILE:arkiosk>)
  endif()
else()
  set(_vm_world_frame true)
endif()
# What the guest needs that the host makes: the emulated camera's frame of the table
# scene (the picture the webcam streams), from the same renderer the HIL tests use.
file(MAKE_DIRECTORY "${_vm_dir}/inputs")
add_test(NAME hil_vm_inputs COMMAND ${_vm_world_frame})
set_tests_properties(hil_vm_inputs PROPERTIES FIXTURES_SETUP hil_vm_inputs TIMEOUT 60 LABELS vm)

file(GENERATE OUTPUT "${_vm_dir}/plan.txt" CONTENT "${_vm_plan_1}")
file(GENERATE OUTPUT "${_vm_dir}/plan-2.txt" CONTENT "${_vm_plan_2}")
# The stage's limit: the first boot's plan, or the second's after the 2 minutes the
# first takes to time the kernel, whichever is longer; 13 minutes of CI at most. At 570 s
# a slow hour of TCG (every guest test 1.3-1.5x its usual time) ran both boots past it
# with one test each to go (0ef6433's fresh-clone run, 2026-12-25); by the times of
# those tests they would have ended at 620-700 s. In a usual hour both end near 505 s.
math(EXPR _vm_seconds "${_vm_seconds_2} + 120")
if(_vm_seconds_1 GREATER _vm_seconds)
  set(_vm_seconds ${_vm_seconds_1})
endif()
if(_vm_seconds GREATER 780)
  set(_vm_seconds 780)
endif()
add_test(NAME hil_vm_boot
  COMMAND bash "${PROJECT_SOURCE_DIR}/hil/vm/stage" --first "${_vm_dir}/plan.txt" --results "${_vm_dir}/results-1"
          --second "${_vm_dir}/plan-2.txt" --results-2 "${_vm_dir}/results-2" --after tracker_stream
          --timeout ${_vm_seconds} --accel auto --gpu-2 both)
math(EXPR _vm_ctest_timeout "${_vm_seconds} + 30")
# Alone: the guest's 1 kHz stream needs a host core to itself (beside a busy neighbour
# the VM fell to 235 reports a second); the second boot starts after it.
set_tests_properties(hil_vm_boot PROPERTIES FIXTURES_SETUP hil_vm FIXTURES_REQUIRED hil_vm_inputs
  TIMEOUT ${_vm_ctest_timeout} LABELS vm RUN_SERIAL TRUE)
