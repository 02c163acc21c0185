# The tests that only a build without a sanitizer can run: the demo and the paper's
# scenarios are timed for the program at full speed, and the descriptor audit would count
# the sanitizer runtime's own. tests/CMakeLists.txt includes this file in such a build;
# the ci build runs these alone (ARKIOSK_FULL_SPEED_TESTS_ONLY), as everything else runs
# in asan-ubsan (docs/testing.md).

# `arkiosk demo --headless --out DIR` (the README's first command): every figure's PNG
# and every scene's video, from the real appliance on the emulated devices. Its story is
# timed for a build at full speed (the lamp is grabbed 5 s after arkiosk-emulate starts
# the trajectory's clock); a sanitizer build is several times slower to come up.
if(ARKIOSK_TEST_EMULATION AND ARKIOSK_WITH_HIDAPI AND ARKIOSK_WITH_GPIOD)
  add_test(NAME hil_demo_cli
    COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/hil/demo_cli_test.sh" $<TARGET_FILE:arkiosk> "${CMAKE_BINARY_DIR}/artifacts/demo")
  set_tests_properties(hil_demo_cli PROPERTIES TIMEOUT 600
    ENVIRONMENT "ARKIOSK_EMULATE=$<TARGET_FILE:arkiosk-emulate>")
endif()

# The paper's figures end to end (hil/scenarios): the real appliance on the emulated
# devices, its outcome checked against the scene's geometry. Timed like the demo.
if(ARKIOSK_TEST_EMULATION AND ARKIOSK_WITH_HIDAPI AND ARKIOSK_WITH_GPIOD)
  # One per figure, one per field flow through `arkiosk run`, and the moving camera. The
  # ones that walk the menu by the buttons check that the libgpiod the appliance loaded
  # is the one this build found (the ci-gpiod2 build runs them on libgpiod 2).
  foreach(_scenario fig_4_1 fig_5_1 fig_5_2 fig_6_1 fig_6_2 field_camera field_pointer field_registration
                    moving_camera carried_object)
    add_test(NAME hil_scenario_${_scenario}
      COMMAND bash "${PROJECT_SOURCE_DIR}/hil/scenarios/${_scenario}.sh" $<TARGET_FILE:arkiosk>
              "${CMAKE_BINARY_DIR}/artifacts/scenarios/${_scenario}")
    set_tests_properties(hil_scenario_${_scenario} PROPERTIES TIMEOUT 300
      ENVIRONMENT "ARKIOSK_EMULATE=$<TARGET_FILE:arkiosk-emulate>;ARKIOSK_BUTTONS_LIBRARY=libgpiod ${GPIOD_VERSION}")
  endforeach()
endif()

# The field-calibration flows in one process (FieldRig), here on the system's libgpiod 1.6
# as asan-ubsan runs them on libgpiod 2 (hil/field_rig.cmake).
# (A build that runs every test has defined it already.)
if(ARKIOSK_WITH_UMOCKDEV AND ARKIOSK_WITH_HIDAPI AND ARKIOSK_WITH_GPIOD AND NOT TARGET hil_field_calibration_test)
  include(hil/field_rig.cmake)
endif()

# No network socket, every descriptor in docs/security.md, bad permissions refused. A
# sanitizer's runtime holds descriptors of its own, which are not the program's.
if(ARKIOSK_WITH_UMOCKDEV AND ARKIOSK_WITH_HIDAPI)
  add_test(NAME security_run
    COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/security/security_test.sh" $<TARGET_FILE:arkiosk> $<TARGET_FILE:arkiosk-emulate>
            "${PROJECT_SOURCE_DIR}/docs/security.md")
  set_tests_properties(security_run PROPERTIES TIMEOUT 300 SKIP_RETURN_CODE 77)
endif()

# Debian 12's own kernel in qemu under the devices (hil/vm): the guest runs this build's
# program, at full speed, as TCG already makes it several times slower.
include(hil/vm.cmake)
