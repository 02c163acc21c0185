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
set(_vm_plan "")
set(_vm_seconds 60)  # the boot and power-off, with room

# arkiosk_vm_test(NAME TIMEOUT_S COMMAND... [HOST_CHECK CHECK...]): COMMAND runs in the
# guest under bash -c, with ARKIOSK_VM_RESULTS (a writable folder) and
# ARKIOSK_VM_KERNEL_MODULES (modprobe -d); CHECK, if given, on the host after it passed.
macro(arkiosk_vm_test name timeout)
  cmake_parse_arguments(_vm "" "" "HOST_CHECK" ${ARGN})
  string(JOIN " " _vm_command ${_vm_UNPARSED_ARGUMENTS})
  string(APPEND _vm_plan "${name} ${timeout} ${_vm_command}\n")
  math(EXPR _vm_seconds "${_vm_seconds} + ${timeout}")
  set(_vm_check "")
  if(_vm_HOST_CHECK)
    set(_vm_check -- ${_vm_HOST_CHECK})
  endif()
  add_test(NAME hil_vm.${name}
    COMMAND bash "${PROJECT_SOURCE_DIR}/hil/vm/result" "${_vm_dir}/results" ${name} ${_vm_check})
  set_tests_properties(hil_vm.${name} PROPERTIES FIXTURES_REQUIRED hil_vm SKIP_RETURN_CODE 77
    TIMEOUT 30 LABELS vm)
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
                  HOST_CHECK bash "${_vm_tests}/tracker_replug_screens.sh" "${_vm_dir}/results/tracker_replug")
endif()

file(GENERATE OUTPUT "${_vm_dir}/plan.txt" CONTENT "${_vm_plan}")
if(_vm_seconds GREATER 570)
  set(_vm_seconds 570)  # the VM stage's budget is 10 minutes of CI
endif()
add_test(NAME hil_vm_boot
  COMMAND bash "${PROJECT_SOURCE_DIR}/hil/vm/run" --plan "${_vm_dir}/plan.txt"
          --results "${_vm_dir}/results" --timeout ${_vm_seconds} --accel auto)
math(EXPR _vm_ctest_timeout "${_vm_seconds} + 30")
# Alone: the guest's 1 kHz stream needs a host core to itself (beside a busy neighbour
# the VM fell to 235 reports a second).
set_tests_properties(hil_vm_boot PROPERTIES FIXTURES_SETUP hil_vm TIMEOUT ${_vm_ctest_timeout} LABELS vm
  RUN_SERIAL TRUE)
