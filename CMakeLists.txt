cmake_minimum_required(VERSION 3.25)
project(arkiosk VERSION 0.1.0 LANGUAGES C CXX
        DESCRIPTION "Augmented-reality kiosk appliance (a modern ECRC Grasp)")

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_C_STANDARD 11)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")

# --- build options --------------------------------------------------------
option(ARKIOSK_WERROR "Treat compiler warnings as errors (CI sets this)" OFF)
option(ARKIOSK_BUILD_TESTS "Build the unit and HIL tests" ON)
# The tests that keep no real time: unit tests of pure code, one-shot commands, faults
# of files, fuzz replays. The ci preset, whose build is there for the program at full
# speed (its HIL, process, scenario, device-fault and bench tests), leaves them to
# asan-ubsan, which runs every test (docs/testing.md).
option(ARKIOSK_FULL_SPEED_TESTS_ONLY "Build and run only the tests that need the program at full speed without a sanitizer (the ci build; tests/full_speed_tests.cmake)" OFF)
option(ARKIOSK_BUILD_BENCH "Build the benchmarks in bench/" ON)
option(ARKIOSK_FUZZ "Build tests/fuzz as libFuzzer binaries (needs clang)" OFF)
set(ARKIOSK_SANITIZE "" CACHE STRING "Sanitizers: empty, 'address;undefined' or 'thread'")

include(ArkioskWarnings)
include(ArkioskDependencies)
include(ArkioskModule)

# The test-only hooks (core/test_hooks.hpp): the --test-* options, the emulated camera
# source, the demo verb and the ARKIOSK_* variables that steer tests. The tests need
# them; the box build (preset box, the Yocto recipe) turns them off. The in-process
# emulation linked into arkiosk needs them and umockdev.
option(ARKIOSK_TEST_HOOKS "the test-only hooks in arkiosk (off for the box)" ON)
include(CMakeDependentOption)
cmake_dependent_option(ARKIOSK_TEST_EMULATION "link the test-only in-process emulation into arkiosk" ON
                       "ARKIOSK_WITH_UMOCKDEV;ARKIOSK_TEST_HOOKS" OFF)
target_compile_definitions(arkiosk_project_options INTERFACE ARKIOSK_TEST_HOOKS=$<BOOL:${ARKIOSK_TEST_HOOKS}>)

if(ARKIOSK_BUILD_TESTS)
  enable_testing()
endif()

# Modules, in dependency order (see docs/architecture.md).
add_subdirectory(firmware)
add_subdirectory(host/core)
add_subdirectory(host/calib)
add_subdirectory(host/world)
add_subdirectory(host/render)
add_subdirectory(host/physics)
add_subdirectory(drivers)
include(ArkioskCompat)  # the drivers against other releases' headers (ci preset)
add_subdirectory(host/control)
add_subdirectory(host/field)
add_subdirectory(host/runtime)
add_subdirectory(host/app)
# The emulated devices: for the tests, the benches and the demo, never on the box.
if(ARKIOSK_BUILD_TESTS OR ARKIOSK_BUILD_BENCH OR ARKIOSK_TEST_HOOKS)
  add_subdirectory(hil)
endif()

if(ARKIOSK_BUILD_TESTS)
  add_subdirectory(tests)
elseif(NOT ARKIOSK_TEST_HOOKS)
  # The box build (preset box, the Yocto recipe): its one test is that the program
  # carries nothing of the tests' (no --test-* option, no emulator, no ARKIOSK_* switch).
  enable_testing()
  add_test(NAME box_build COMMAND python3 "${PROJECT_SOURCE_DIR}/tests/box/box_build_test.py" $<TARGET_FILE:arkiosk>)
  # Its Debian package, made, checked by lintian, installed, run from the installed files
  # alone and purged (root only: it installs onto this machine).
  add_test(NAME box_deb COMMAND bash "${PROJECT_SOURCE_DIR}/tests/box/deb_test.sh" "${CMAKE_BINARY_DIR}")
  set_tests_properties(box_deb PROPERTIES TIMEOUT 300 SKIP_RETURN_CODE 77 RUN_SERIAL TRUE)
endif()
# The box build is the one packaged (cmake/ArkioskPackage.cmake, scripts/package).
if(NOT ARKIOSK_TEST_HOOKS)
  include(ArkioskPackage)
endif()
if(ARKIOSK_BUILD_BENCH)
  add_subdirectory(bench)
endif()

arkiosk_write_module_graph("${CMAKE_BINARY_DIR}/module-graph.md")
arkiosk_print_backend_summary()
