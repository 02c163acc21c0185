include(GoogleTest)

# The tests drive arkiosk through its test-only hooks (core/test_hooks.hpp): the demo,
# the emulated camera, the --test-* options.
if(NOT ARKIOSK_TEST_HOOKS)
  message(FATAL_ERROR "ARKIOSK_TEST_HOOKS is OFF but the tests are on: the tests need arkiosk's test-only hooks. "
                      "Turn the tests off as well (-DARKIOSK_BUILD_TESTS=OFF, as the box preset does), or the "
                      "hooks on.")
endif()

# The tests' own files may be compiled with other flags than the code under test
# (ARKIOSK_TEST_CODE_FLAGS). The asan-ubsan preset compiles them without UBSan's checks
# (-fno-sanitize=undefined): they are 40 % of that build's compile time, and without
# UBSan a GTest file compiles in three quarters of the time (18.3 s to 14.0 s for
# core/event_log_test.cpp at -O1). ASan still checks their memory accesses, and the
# libraries under test keep every check of both (docs/testing.md, "Time"). -O0 would
# halve their compile time but, measured, made the suite's run 15 minutes instead of 7:
# the tests' own truth (ray casts, reference renders) is heavy code too.
set(ARKIOSK_TEST_CODE_FLAGS "" CACHE STRING "extra compile flags for tests/ files only (asan-ubsan: -fno-sanitize=undefined)")
separate_arguments(_arkiosk_test_code_flags UNIX_COMMAND "${ARKIOSK_TEST_CODE_FLAGS}")
add_compile_options(${_arkiosk_test_code_flags})

set(ARKIOSK_TSAN OFF)
if(ARKIOSK_SANITIZE STREQUAL "thread")
  set(ARKIOSK_TSAN ON)
endif()

# Hardware in the loop: GTest binaries that run under umockdev's preload (the emulated
# devices). Each case is its own ctest entry, <name>.<Suite>.<Case>, run as
# `umockdev-wrapper <binary> --gtest_filter=...` (the discovery too): a skipped case shows
# as skipped in ctest's summary, and each case's time is its own. The sanitizer runtimes
# must come first among preloads, and umockdev's joins them, so the runtime is told not to
# mind, by `env` in front (ctest lists the cases in its own environment, not a test's).
set(ARKIOSK_UMOCKDEV_RUNNER umockdev-wrapper)
if(ARKIOSK_TSAN)
  set(ARKIOSK_UMOCKDEV_RUNNER env
    "TSAN_OPTIONS=verify_interceptor_link_order=0:halt_on_error=1:suppressions=${CMAKE_CURRENT_SOURCE_DIR}/sanitizers/tsan.supp"
    umockdev-wrapper)
elseif(ARKIOSK_SANITIZE)
  set(ARKIOSK_UMOCKDEV_RUNNER env "ASAN_OPTIONS=verify_asan_link_order=0:detect_leaks=0:abort_on_error=1"
    "UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1" umockdev-wrapper)
endif()
# A cross build (scripts/cross) builds them but registers none: umockdev's preload must be
# in the test's own process, and under qemu-user it would be in qemu's.
function(arkiosk_hil_gtest name target timeout)
  if(CMAKE_CROSSCOMPILING)
    return()
  endif()
  set_target_properties(${target} PROPERTIES CROSSCOMPILING_EMULATOR "${ARKIOSK_UMOCKDEV_RUNNER}")
  gtest_discover_tests(${target} DISCOVERY_MODE PRE_TEST TEST_PREFIX "${name}." DISCOVERY_TIMEOUT 60
                       PROPERTIES TIMEOUT ${timeout})
endfunction()

# The ci build (ARKIOSK_FULL_SPEED_TESTS_ONLY) builds and runs only the tests that need
# the program at full speed and no sanitizer runtime beside it (full_speed_tests.cmake);
# asan-ubsan runs every other test, and tsan those whose code starts threads.
if(ARKIOSK_FULL_SPEED_TESTS_ONLY)
  include(full_speed_tests.cmake)
  include(test_costs.cmake)
  return()
endif()

# ctest runs tests side by side (scripts/test passes -j). A unit test that measures time
# runs alone instead, so a neighbour's load cannot fail it: SERIAL here. The device and
# process-level tests hold with a neighbour (the rule at the end of this file).
#
#
# ThreadSanitizer only finds races between threads, so the TSan build leaves out the
# tests whose code starts none (pure computation, parsers, one-shot commands; Mesa's
# and Ceres' own workers are not instrumented): SINGLE_THREADED here, and
# `if(NOT ARKIOSK_TSAN)` round the process-level ones. The asan-ubsan build runs them all.
#
# arkiosk_unit_test(<name> [SERIAL] [SINGLE_THREADED] SOURCES <files> LIBS <targets>
#                   [TIMEOUT <seconds per test>] [ENVIRONMENT <VAR=value>]
#                   [DEFINES <NAME=value>...])
function(arkiosk_unit_test name)
  cmake_parse_arguments(T "SERIAL;SINGLE_THREADED" "TIMEOUT;ENVIRONMENT" "SOURCES;LIBS;DEFINES" ${ARGN})
  if(T_SINGLE_THREADED AND ARKIOSK_TSAN)
    return()
  endif()
  if(NOT T_TIMEOUT)
    set(T_TIMEOUT 120)
  endif()
  # One label, unit-<module under test> (core_camera_test: unit-core; drivers_gpio_*:
  # unit-gpio), so a build can run every unit test (ctest -L '^unit-') or a module's
  # alone (scripts/cross --modules). One: gtest_discover_tests flattens a list value.
  string(REGEX REPLACE "^(drivers_)?([a-z]+)_.*" "\\2" _module "${name}")
  set(_properties TIMEOUT ${T_TIMEOUT} LABELS "unit-${_module}")
  set_property(GLOBAL APPEND PROPERTY ARKIOSK_UNIT_TESTS "${name} ${_module}")
  if(T_SERIAL)
    list(APPEND _properties RUN_SERIAL TRUE)
  endif()
  if(T_ENVIRONMENT)
    list(APPEND _properties ENVIRONMENT "${T_ENVIRONMENT}")
  endif()
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest_main arkiosk_project_options)
  if(T_DEFINES)
    target_compile_definitions(${name} PRIVATE ${T_DEFINES})
  endif()
  gtest_discover_tests(${name} DISCOVERY_MODE PRE_TEST PROPERTIES ${_properties})
endfunction()

# Processes that draw with llvmpipe: under ASan, UBSan's per-thread state of
# Mesa's worker threads is reported as a leak at exit with a stack LSan cannot unwind
# (so tests/sanitizers/lsan.supp cannot name it). Leak checking is off for them alone;
# ASan's and UBSan's error checks still run.
set(ARKIOSK_LLVMPIPE_ASAN "ASAN_OPTIONS=detect_leaks=0:abort_on_error=1:strict_string_checks=1")

arkiosk_unit_test(core_camera_test SINGLE_THREADED SOURCES core/camera_test.cpp
  LIBS arkiosk::core opencv_core opencv_calib3d)
arkiosk_unit_test(core_gl_projection_test SINGLE_THREADED SOURCES core/gl_projection_test.cpp LIBS arkiosk::core)
arkiosk_unit_test(core_depth_test SINGLE_THREADED SOURCES core/depth_test.cpp LIBS arkiosk::core)
arkiosk_unit_test(core_transform_test SINGLE_THREADED SOURCES core/transform_test.cpp LIBS arkiosk::core)
arkiosk_unit_test(core_config_test SINGLE_THREADED SOURCES core/config_test.cpp LIBS arkiosk::core)
arkiosk_unit_test(core_enum_names_test SINGLE_THREADED SOURCES core/enum_names_test.cpp LIBS arkiosk::core)
arkiosk_unit_test(core_state_store_test SERIAL SOURCES core/state_store_test.cpp LIBS arkiosk::core)
arkiosk_unit_test(core_event_log_test SOURCES core/event_log_test.cpp LIBS arkiosk::core)
arkiosk_unit_test(core_time_test SERIAL SOURCES core/time_test.cpp LIBS arkiosk::core)
arkiosk_unit_test(core_latest_value_test SOURCES core/latest_value_test.cpp LIBS arkiosk::core)
arkiosk_unit_test(core_spsc_queue_test SOURCES core/spsc_queue_test.cpp LIBS arkiosk::core)
arkiosk_unit_test(core_periodic_thread_test SERIAL SOURCES core/periodic_thread_test.cpp LIBS arkiosk::core)

# The real GPU path: Mesa's llvmpipe rasterises through the projection (EGL surfaceless).
arkiosk_unit_test(core_gl_raster_test SINGLE_THREADED SOURCES core/gl_raster_test.cpp
  LIBS arkiosk::core PkgConfig::EGL PkgConfig::GLESV2 ENVIRONMENT "${ARKIOSK_LLVMPIPE_ASAN}")

# The emulated camera's ground truth against a ray cast of the same world (llvmpipe).
arkiosk_unit_test(hil_emulated_camera_test SERIAL SINGLE_THREADED SOURCES hil/emulated_camera_test.cpp
  LIBS arkiosk::hil_camera TIMEOUT 300 ENVIRONMENT "${ARKIOSK_LLVMPIPE_ASAN}")

# Stereo depth on a synthetic pair and on Middlebury's Aloe pair (opencv-doc).
arkiosk_unit_test(world_stereo_depth_test SINGLE_THREADED SOURCES world/stereo_depth_test.cpp
  LIBS arkiosk::world opencv_core opencv_imgcodecs TIMEOUT 300)
# Rectification of an unrectified pair: a textured plane seen through two distorted,
# turned cameras, with its analytic depth; and bad rigs named.
arkiosk_unit_test(world_stereo_rig_test SINGLE_THREADED SOURCES world/stereo_rig_test.cpp
  LIBS arkiosk::world opencv_core opencv_imgproc opencv_calib3d TIMEOUT 300)
# Depth-map files and the depth sources behind world::DepthSource.
arkiosk_unit_test(world_depth_map_io_test SINGLE_THREADED SOURCES world/depth_map_io_test.cpp LIBS arkiosk::world)
arkiosk_unit_test(world_depth_source_test SINGLE_THREADED SOURCES world/depth_source_test.cpp LIBS arkiosk::world)
# Rectified stereo depth of the table scene, rendered by the emulated camera from two
# unrectified cameras, against its ground truth (llvmpipe).
arkiosk_unit_test(hil_stereo_rig_test SERIAL SINGLE_THREADED SOURCES hil/stereo_rig_test.cpp
  LIBS arkiosk::hil_camera arkiosk::world TIMEOUT 300
  ENVIRONMENT "${ARKIOSK_LLVMPIPE_ASAN}"
  DEFINES ARKIOSK_SCENES_DIR="${PROJECT_SOURCE_DIR}/hil/scenes")

# The compositor on llvmpipe against ray-cast ground truth.
arkiosk_unit_test(render_compositor_test SINGLE_THREADED SOURCES render/compositor_test.cpp LIBS arkiosk::render
  ENVIRONMENT "${ARKIOSK_LLVMPIPE_ASAN}")
arkiosk_unit_test(render_compositor_options_test SINGLE_THREADED SOURCES render/compositor_options_test.cpp
  LIBS arkiosk::render ENVIRONMENT "${ARKIOSK_LLVMPIPE_ASAN}")
arkiosk_unit_test(render_video_frame_test SINGLE_THREADED SOURCES render/video_frame_test.cpp
  LIBS arkiosk::render PkgConfig::EGL opencv_core opencv_imgproc ENVIRONMENT "${ARKIOSK_LLVMPIPE_ASAN}")
arkiosk_unit_test(render_mesh_test SINGLE_THREADED SOURCES render/mesh_test.cpp LIBS arkiosk::render)
# The virtual objects' shadows against a ray cast from the light (llvmpipe).
arkiosk_unit_test(render_shadow_test SINGLE_THREADED SOURCES render/shadow_test.cpp LIBS arkiosk::render
  ENVIRONMENT "${ARKIOSK_LLVMPIPE_ASAN}")
# Light estimation against frames of known luminance and published illuminants.
arkiosk_unit_test(render_light_estimate_test SINGLE_THREADED SOURCES render/light_estimate_test.cpp LIBS arkiosk::render)
# glTF 2.0: generated boxes against the ray cast, PBR at analytic points, assimp-testmodels.
arkiosk_unit_test(render_gltf_test SINGLE_THREADED SOURCES render/gltf_test.cpp
  LIBS arkiosk::render nlohmann_json::nlohmann_json PkgConfig::GLESV2 ENVIRONMENT "${ARKIOSK_LLVMPIPE_ASAN}")
arkiosk_unit_test(render_scene_test SINGLE_THREADED SOURCES render/scene_test.cpp LIBS arkiosk::render
  DEFINES ARKIOSK_SCENES_DIR="${PROJECT_SOURCE_DIR}/hil/scenes")
# The registered models' depth (world::DepthSource) against a ray cast (llvmpipe).
arkiosk_unit_test(render_model_depth_source_test SINGLE_THREADED SOURCES render/model_depth_source_test.cpp
  LIBS arkiosk::render ENVIRONMENT "${ARKIOSK_LLVMPIPE_ASAN}")

if(NOT ARKIOSK_TSAN)
# Every shader through Khronos' reference compiler, independent of the GL driver.
find_program(ARKIOSK_GLSLANG glslangValidator)
if(NOT ARKIOSK_GLSLANG)
  message(FATAL_ERROR "arkiosk: glslangValidator was not found. Install the Debian package 'glslang-tools'.")
endif()
file(GLOB _arkiosk_shaders CONFIGURE_DEPENDS "${PROJECT_SOURCE_DIR}/host/render/shaders/*")
add_test(NAME render_glsl COMMAND ${ARKIOSK_GLSLANG} ${_arkiosk_shaders})
# The variants the compositor links (a macro defined after #version), each linked with
# its vertex shader so the interfaces must match too.
set(_sh "${PROJECT_SOURCE_DIR}/host/render/shaders")
foreach(_variant "ARKIOSK_FORMAT=0;fullscreen.vert;background.frag" "ARKIOSK_FORMAT=1;fullscreen.vert;background.frag"
                 "ARKIOSK_FORMAT=2;fullscreen.vert;background.frag" "ARKIOSK_SOFT=0;mesh.vert;lit.frag"
                 "ARKIOSK_SOFT=1;mesh.vert;lit.frag" "ARKIOSK_TEXTURED=0;mesh.vert;lit.frag"
                 "ARKIOSK_FROM_DEPTH_BUFFER=0;window_polygon.vert;shadow_receive.frag"
                 "ARKIOSK_REAL_MODELS=0;window_polygon.vert;shadow_receive.frag")
  list(GET _variant 0 _define)
  list(GET _variant 1 _vert)
  list(GET _variant 2 _frag)
  add_test(NAME render_glsl_${_define} COMMAND ${ARKIOSK_GLSLANG} -l -D${_define} "${_sh}/${_vert}" "${_sh}/${_frag}")
endforeach()
endif()

# The arkiosk command, run as a user would.
# host/control: Fig. 6.1 (manipulation, the real-time loop) and Fig. 6.2 (drops) on the
# paper's scenes, their depth maps rendered with llvmpipe.
arkiosk_unit_test(control_manipulation_test SERIAL SOURCES control/manipulation_test.cpp physics/allocation_counter.cpp
  LIBS arkiosk::control TIMEOUT 300 ENVIRONMENT "${ARKIOSK_LLVMPIPE_ASAN}")
# Motion to photon: the pointer's object predicted to its frame's presentation.
arkiosk_unit_test(control_prediction_test SINGLE_THREADED SOURCES control/prediction_test.cpp LIBS arkiosk::control)
arkiosk_unit_test(control_drop_test SINGLE_THREADED SOURCES control/drop_test.cpp LIBS arkiosk::control nlohmann_json::nlohmann_json TIMEOUT 300
  ENVIRONMENT "${ARKIOSK_LLVMPIPE_ASAN}" DEFINES ARKIOSK_TEST_SCENES="${PROJECT_SOURCE_DIR}/hil/scenes")
target_compile_definitions(control_manipulation_test PRIVATE ARKIOSK_TEST_SCENES="${PROJECT_SOURCE_DIR}/hil/scenes")

# The self-check draws (the composite, the drops' depth map) with llvmpipe, and
# `arkiosk run` comes up twice (its reader and render threads: TSan keeps this one).
add_test(NAME app_cli
  COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/app/cli_test.sh" $<TARGET_FILE:arkiosk>
          "${CMAKE_CURRENT_SOURCE_DIR}/app/data")
set_tests_properties(app_cli PROPERTIES TIMEOUT 120 ENVIRONMENT
  "${ARKIOSK_LLVMPIPE_ASAN};TSAN_OPTIONS=halt_on_error=1:suppressions=${CMAKE_CURRENT_SOURCE_DIR}/sanitizers/tsan.supp")
# Each drawing and physics mode takes effect in `arkiosk run` (its threads: TSan's too).
add_test(NAME app_run_modes
  COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/app/run_modes_test.sh" $<TARGET_FILE:arkiosk> "${PROJECT_SOURCE_DIR}/hil/scenes")
set_tests_properties(app_run_modes PROPERTIES TIMEOUT 300 ENVIRONMENT
  "${ARKIOSK_LLVMPIPE_ASAN};TSAN_OPTIONS=halt_on_error=1:suppressions=${CMAKE_CURRENT_SOURCE_DIR}/sanitizers/tsan.supp")
# One-shot commands (no thread of ours): not in the TSan build.
if(NOT ARKIOSK_TSAN)
add_test(NAME app_calibration_cli
  COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/app/calibration_cli_test.sh" $<TARGET_FILE:arkiosk>
          "${CMAKE_CURRENT_SOURCE_DIR}/app/data" "${CMAKE_CURRENT_SOURCE_DIR}/data/pivot")
set_tests_properties(app_calibration_cli PROPERTIES TIMEOUT 300)
add_test(NAME app_render_cli
  COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/app/render_cli_test.sh" $<TARGET_FILE:arkiosk>
          "${CMAKE_CURRENT_SOURCE_DIR}/app/data" "$<IF:$<BOOL:${ARKIOSK_WITH_GLFW}>,window,>"
          "$<IF:$<BOOL:${ARKIOSK_WITH_KMS}>,kms,>")
# The paper's scenes rendered at 1280x720 are kept in build/<preset>/artifacts/ to look at.
set_tests_properties(app_render_cli PROPERTIES TIMEOUT 300 RESOURCE_LOCK xvfb
  ENVIRONMENT "${ARKIOSK_LLVMPIPE_ASAN};ARKIOSK_ARTIFACTS=${CMAKE_BINARY_DIR}/artifacts/scenes")

add_test(NAME app_drop_cli COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/app/drop_cli_test.sh" $<TARGET_FILE:arkiosk>)
set_tests_properties(app_drop_cli PROPERTIES TIMEOUT 300 ENVIRONMENT "${ARKIOSK_LLVMPIPE_ASAN}")
endif()
add_test(NAME app_camera_cli
  COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/app/camera_cli_test.sh" $<TARGET_FILE:arkiosk>
          "${CMAKE_CURRENT_SOURCE_DIR}/app/data" "$<IF:$<BOOL:${ARKIOSK_WITH_LIBCAMERA}>,libcamera,>"
          $<TARGET_FILE:shared_camera_writer>)
set_tests_properties(app_camera_cli PROPERTIES TIMEOUT 120 ENVIRONMENT "${ARKIOSK_LLVMPIPE_ASAN}")

# Checks of the sources and the build itself, and the parsers' fuzz corpora: the same in
# every build but TSan's, which has no thread to watch in them.
if(NOT ARKIOSK_TSAN)
# docs/architecture.md must show the module graph CMake really built.
add_test(NAME docs_module_graph
  COMMAND ${CMAKE_COMMAND} -DGENERATED=${CMAKE_BINARY_DIR}/module-graph.md
          -DDOC=${PROJECT_SOURCE_DIR}/docs/architecture.md
          -P "${CMAKE_CURRENT_SOURCE_DIR}/docs/check_module_graph.cmake")

# etc/arkiosk.toml documents every key with its default: it must load and match the code.
add_test(NAME etc_example_config
  COMMAND bash -c "tail -n +4 \"$1\" | diff -u - <(\"$0\" --config \"$1\" config show)"
          $<TARGET_FILE:arkiosk> "${PROJECT_SOURCE_DIR}/etc/arkiosk.toml")
add_subdirectory(fuzz)

# The Yocto layer (issue 10) without bitbake: oelint-adv reports nothing on it,
# systemd-analyze verifies and rates the unit, the udev rule names the firmware's
# VID:PID, the licence checksum and the kas files hold. And what `cmake --install` puts
# where the recipe expects it.
if(NOT ARKIOSK_TSAN)
  add_test(NAME meta_layer
    COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/meta_layer/check_layer.sh" $<TARGET_FILE:arkiosk> "${PROJECT_SOURCE_DIR}"
            "${PROJECT_SOURCE_DIR}/.venv-tools/bin/oelint-adv")
  set_tests_properties(meta_layer PROPERTIES TIMEOUT 120)
  add_test(NAME cmake_install_layout
    COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/meta_layer/install_layout_test.sh" "${CMAKE_BINARY_DIR}")
  # A library from a side folder (scripts/side-packages: libgpiod 2) is found through the
  # build's RPATH; the installed program has none, as a package's must not, so the test
  # says where that library is.
  if(ARKIOSK_WITH_GPIOD AND pkgcfg_lib_GPIOD_gpiod MATCHES "/build/side/")
    get_filename_component(_side_lib_dir "${pkgcfg_lib_GPIOD_gpiod}" DIRECTORY)
    set_tests_properties(cmake_install_layout PROPERTIES ENVIRONMENT "LD_LIBRARY_PATH=${_side_lib_dir}")
  endif()
endif()

# Configuration itself: missing dependencies are named, backends switch off explicitly.
add_test(NAME cmake_missing_dependency
  COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/cmake/missing_dependency_test.sh"
          "${PROJECT_SOURCE_DIR}" "${CMAKE_CURRENT_BINARY_DIR}/missing-dependency")
set_tests_properties(cmake_missing_dependency PROPERTIES TIMEOUT 300)
endif()

# The test run's own report: skips checked against tests/skips-allowed.txt, times against
# their budgets (scripts/test-report, which scripts/test runs after each build's tests).
if(NOT ARKIOSK_TSAN)
  add_test(NAME scripts_test_report COMMAND python3 "${CMAKE_CURRENT_SOURCE_DIR}/scripts/test_report_test.py")
endif()

# The tracker firmware: the core on the host, and the Cortex-M0+ image.
arkiosk_unit_test(firmware_tracker_core_test SINGLE_THREADED SOURCES firmware/tracker_core_test.cpp
  LIBS arkiosk::firmware)
arkiosk_unit_test(firmware_usb_descriptors_test SINGLE_THREADED SOURCES firmware/usb_descriptors_test.cpp
  LIBS arkiosk::firmware)
if(ARKIOSK_WITH_MCU_FIRMWARE AND NOT ARKIOSK_TSAN)
  add_test(NAME firmware_m0plus_image
    COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/firmware/m0plus_image_test.sh"
            "${ARKIOSK_MCU_FIRMWARE_ELF}")
endif()

# The button debouncer: bounce, long press and auto-repeat against scripted contacts.
arkiosk_unit_test(drivers_gpio_debounce_test SOURCES drivers/gpio_debounce_test.cpp LIBS arkiosk::gpio)
# The tracker driver's pure parts: the report parser (against the firmware's packer),
# clock mapping and the pose history.
arkiosk_unit_test(drivers_tracker_report_test SINGLE_THREADED SOURCES drivers/tracker_report_test.cpp
  LIBS arkiosk::tracker arkiosk::firmware)
arkiosk_unit_test(drivers_tracker_timing_test SINGLE_THREADED SOURCES drivers/tracker_timing_test.cpp
  LIBS arkiosk::tracker)
if(ARKIOSK_WITH_HIDAPI)  # TrackerStream is built with the device code
  arkiosk_unit_test(drivers_tracker_stream_test SOURCES drivers/tracker_stream_test.cpp
    LIBS arkiosk::tracker arkiosk::firmware)
endif()
include(drivers/display_tests.cmake)
include(drivers/camera_tests.cmake)

# The real hidapi + libudev against the emulated tracker.
if(ARKIOSK_WITH_UMOCKDEV AND ARKIOSK_WITH_HIDAPI)
  add_executable(hil_tracker_test hil/tracker_hil_test.cpp)
  target_link_libraries(hil_tracker_test PRIVATE arkiosk::hil arkiosk::tracker
                        GTest::gtest_main arkiosk_project_options)
  arkiosk_hil_gtest(hil_tracker hil_tracker_test 180)
endif()
# The button driver against the emulated GPIO chip: the real libgpiod under umockdev.
if(ARKIOSK_WITH_UMOCKDEV AND ARKIOSK_WITH_GPIOD)
  add_executable(hil_gpio_test hil/gpio_hil_test.cpp)
  target_link_libraries(hil_gpio_test PRIVATE arkiosk::hil_gpio arkiosk::gpio GTest::gtest_main arkiosk_project_options)
  arkiosk_hil_gtest(hil_gpio hil_gpio_test 120)
  # The emulated chip's v2 ABI with the kernel's structs, whichever libgpiod is built.
  add_executable(hil_gpio_uapi_v2_test hil/gpio_uapi_v2_hil_test.cpp)
  target_link_libraries(hil_gpio_uapi_v2_test PRIVATE arkiosk::hil_gpio GTest::gtest_main arkiosk_project_options)
  arkiosk_hil_gtest(hil_gpio_uapi_v2 hil_gpio_uapi_v2_test 60)
endif()
# Both emulators in one process on the shared testbed: the tracker through hidapi and
# the buttons through libgpiod at once, through an unplug, a replug and a stop.
if(ARKIOSK_WITH_UMOCKDEV AND ARKIOSK_WITH_GPIOD AND ARKIOSK_WITH_HIDAPI)
  add_executable(hil_shared_testbed_test hil/shared_testbed_hil_test.cpp)
  target_link_libraries(hil_shared_testbed_test PRIVATE arkiosk::hil arkiosk::hil_gpio arkiosk::tracker arkiosk::gpio
                        GTest::gtest_main arkiosk_project_options)
  arkiosk_hil_gtest(hil_shared_testbed hil_shared_testbed_test 120)
endif()
# Fig. 6.1 through the real tracker path: emulated tracker -> hidapi -> TrackerStream ->
# the real-time loop, against the wall scene's rendered depth map.
if(ARKIOSK_WITH_UMOCKDEV AND ARKIOSK_WITH_HIDAPI)
  add_executable(hil_manipulation_test hil/manipulation_hil_test.cpp)
  target_link_libraries(hil_manipulation_test PRIVATE arkiosk::hil arkiosk::control arkiosk::tracker
                        GTest::gtest_main arkiosk_project_options)
  target_include_directories(hil_manipulation_test PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}/control")
  target_compile_definitions(hil_manipulation_test PRIVATE ARKIOSK_TEST_SCENES="${PROJECT_SOURCE_DIR}/hil/scenes")
  arkiosk_hil_gtest(hil_manipulation hil_manipulation_test 180)
endif()
# The field-calibration flows end to end (hil/field_rig.cmake; the ci build runs them too).
# Not in the TSan build: there the emulated tracker's reads (umockdev's socket round trip,
# instrumented) fall up to 0.4-0.9 s behind the device, past the flows' timing
# (docs/testing.md).
if(ARKIOSK_WITH_UMOCKDEV AND ARKIOSK_WITH_HIDAPI AND ARKIOSK_WITH_GPIOD AND NOT ARKIOSK_SANITIZE STREQUAL "thread")
  include(hil/field_rig.cmake)
endif()
if(ARKIOSK_WITH_UMOCKDEV AND ARKIOSK_WITH_HIDAPI)
  add_test(NAME hil_tracker_cli
    COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/hil/tracker_cli_test.sh"
            $<TARGET_FILE:arkiosk> $<TARGET_FILE:arkiosk-emulate> "${PROJECT_SOURCE_DIR}/hil/trajectories")
  add_test(NAME hil_camera_cli
    COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/hil/camera_cli_test.sh" $<TARGET_FILE:arkiosk> $<TARGET_FILE:arkiosk-emulate>)
  set_tests_properties(hil_camera_cli PROPERTIES TIMEOUT 180
    ENVIRONMENT "ASAN_OPTIONS=verify_asan_link_order=0:detect_leaks=0:abort_on_error=1;TSAN_OPTIONS=verify_interceptor_link_order=0:halt_on_error=1:suppressions=${CMAKE_CURRENT_SOURCE_DIR}/sanitizers/tsan.supp")
  set_tests_properties(hil_tracker_cli PROPERTIES TIMEOUT 120
    ENVIRONMENT "ASAN_OPTIONS=verify_asan_link_order=0:detect_leaks=0:abort_on_error=1;TSAN_OPTIONS=verify_interceptor_link_order=0:halt_on_error=1:suppressions=${CMAKE_CURRENT_SOURCE_DIR}/sanitizers/tsan.supp")
endif()

# The appliance (`arkiosk run`) with its tracker plugged in late: it comes up, says what
# is missing on screen, picks the tracker up, and stops on SIGTERM within 1 s (the
# sanitizer builds, several times slower a frame, within 5 s).
if(ARKIOSK_WITH_UMOCKDEV AND ARKIOSK_WITH_HIDAPI)
  # The sanitizer builds also take longer to come up: the tracker is plugged in later.
  if(ARKIOSK_SANITIZE)
    set(_arkiosk_stop_bound 5)
    set(_arkiosk_plug_at 15)
  else()
    set(_arkiosk_stop_bound 1)
    set(_arkiosk_plug_at 4)
  endif()
  add_test(NAME hil_run_cli
    COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/hil/run_cli_test.sh" $<TARGET_FILE:arkiosk> $<TARGET_FILE:arkiosk-emulate>
            "${CMAKE_BINARY_DIR}/artifacts/run" ${_arkiosk_stop_bound} ${_arkiosk_plug_at})
  set_tests_properties(hil_run_cli PROPERTIES TIMEOUT 300
    ENVIRONMENT "ASAN_OPTIONS=verify_asan_link_order=0:detect_leaks=0:abort_on_error=1;TSAN_OPTIONS=verify_interceptor_link_order=0:halt_on_error=1:suppressions=${CMAKE_CURRENT_SOURCE_DIR}/sanitizers/tsan.supp")
endif()

# The service protocol (issue 10): `arkiosk run` against a stand-in for systemd's notify
# socket says READY=1, feeds a 1 s watchdog while both loops run, and starves it once the
# real-time loop is made to hang. The sanitizer builds come up slower: the hang comes later.
if(ARKIOSK_WITH_UMOCKDEV AND ARKIOSK_WITH_HIDAPI)
  if(ARKIOSK_SANITIZE)
    set(_arkiosk_stall_at 15)
  else()
    set(_arkiosk_stall_at 5)
  endif()
  add_test(NAME hil_service_notify
    COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/hil/service_notify_test.sh" $<TARGET_FILE:arkiosk> $<TARGET_FILE:arkiosk-emulate>
            "${CMAKE_BINARY_DIR}/artifacts/service_notify" ${_arkiosk_stall_at})
  set_tests_properties(hil_service_notify PROPERTIES TIMEOUT 180
    ENVIRONMENT "ASAN_OPTIONS=verify_asan_link_order=0:detect_leaks=0:abort_on_error=1;TSAN_OPTIONS=verify_interceptor_link_order=0:halt_on_error=1:suppressions=${CMAKE_CURRENT_SOURCE_DIR}/sanitizers/tsan.supp")
endif()

# The real arkiosk process in its field menu, with the test-only in-process emulation.
if(ARKIOSK_TEST_EMULATION AND ARKIOSK_WITH_HIDAPI AND ARKIOSK_WITH_GPIOD)
  add_test(NAME hil_field_cli
    COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/hil/field_cli_test.sh" $<TARGET_FILE:arkiosk> $<TARGET_FILE:arkiosk-emulate>
            "${PROJECT_SOURCE_DIR}/hil/trajectories")
  set_tests_properties(hil_field_cli PROPERTIES TIMEOUT 300
    ENVIRONMENT "ASAN_OPTIONS=verify_asan_link_order=0:detect_leaks=0:abort_on_error=1:strict_string_checks=1;TSAN_OPTIONS=verify_interceptor_link_order=0:halt_on_error=1:suppressions=${CMAKE_CURRENT_SOURCE_DIR}/sanitizers/tsan.supp")
endif()

if(NOT ARKIOSK_TSAN)
# The report descriptor through an independent HID parser (hid-tools, in .venv-tools).
add_executable(print_report_descriptor hil/print_report_descriptor.c)
target_link_libraries(print_report_descriptor PRIVATE arkiosk::protocol arkiosk_project_options)
set(ARKIOSK_TOOLS_PYTHON "${PROJECT_SOURCE_DIR}/.venv-tools/bin/python")
add_test(NAME protocol_report_descriptor
  COMMAND bash -c "[ -x \"$0\" ] || { echo \"$0 is missing: run scripts/setup\"; exit 1; }; exec \"$0\" \"$1\" \"$2\""
          "${ARKIOSK_TOOLS_PYTHON}" "${CMAKE_CURRENT_SOURCE_DIR}/hil/check_report_descriptor.py"
          $<TARGET_FILE:print_report_descriptor>)
endif()
arkiosk_unit_test(drivers_tracker_recording_test SERIAL SOURCES drivers/tracker_recording_test.cpp
  LIBS arkiosk::tracker)
if(ARKIOSK_WITH_UMOCKDEV)
  # The USB/IP server of the VM stage, with the test in the kernel's place (hil/vm).
  arkiosk_unit_test(hil_usbip_test SOURCES hil/usbip_test.cpp
    LIBS arkiosk::hil_usbip arkiosk::hil arkiosk::tracker arkiosk::firmware)
  arkiosk_unit_test(hil_trajectory_test SINGLE_THREADED SOURCES hil/trajectory_test.cpp LIBS arkiosk::hil
    DEFINES ARKIOSK_TRAJECTORY_DIR="${PROJECT_SOURCE_DIR}/hil/trajectories")
  # The target camera's view script: loads, steps view to view, bad input named.
  arkiosk_unit_test(hil_target_views_test SINGLE_THREADED SOURCES hil/target_views_test.cpp LIBS arkiosk::hil_camera
    DEFINES ARKIOSK_TRAJECTORY_DIR="${PROJECT_SOURCE_DIR}/hil/trajectories")
  arkiosk_unit_test(hil_rig_test SINGLE_THREADED SOURCES hil/rig_test.cpp LIBS arkiosk::hil arkiosk::hil_camera
    DEFINES ARKIOSK_SCENES_DIR="${PROJECT_SOURCE_DIR}/hil/scenes")
endif()

# Calibration, against the real data in tests/data (copied from ../shared/data).
arkiosk_unit_test(calib_pivot_test SINGLE_THREADED SOURCES calib/pivot_test.cpp LIBS arkiosk::calib
  DEFINES ARKIOSK_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data")
# TIMEOUT: 20 single-view solves of 2700 points take about 90 s under ASan.
arkiosk_unit_test(calib_camera_test SINGLE_THREADED SOURCES calib/camera_calibration_test.cpp
  LIBS arkiosk::calib opencv_core opencv_calib3d opencv_imgproc opencv_imgcodecs opencv_aruco
  TIMEOUT 400)
arkiosk_unit_test(calib_registration_test SINGLE_THREADED SOURCES calib/registration_test.cpp LIBS arkiosk::calib)
arkiosk_unit_test(calib_input_files_test SINGLE_THREADED SOURCES calib/input_files_test.cpp LIBS arkiosk::calib)

# Depth-based collision and gravity settling against analytic worlds (planes, boxes).
arkiosk_unit_test(physics_depth_collision_test SINGLE_THREADED SOURCES physics/depth_collision_test.cpp LIBS arkiosk::physics)
arkiosk_unit_test(physics_gravity_test SINGLE_THREADED SOURCES physics/gravity_test.cpp physics/allocation_counter.cpp
  LIBS arkiosk::physics)
arkiosk_unit_test(physics_model_world_test SINGLE_THREADED SOURCES physics/model_world_test.cpp LIBS arkiosk::physics)

# The appliance's device watch (retries, the missing-device lines) and its calibration
# restored from the state store, with the scene standing in for what is missing.
arkiosk_unit_test(runtime_device_watch_test SINGLE_THREADED SOURCES runtime/device_watch_test.cpp LIBS arkiosk::runtime)
arkiosk_unit_test(runtime_modes_test SINGLE_THREADED SOURCES runtime/modes_test.cpp LIBS arkiosk::runtime)
arkiosk_unit_test(runtime_snapshots_test SINGLE_THREADED SOURCES runtime/snapshots_test.cpp LIBS arkiosk::runtime)
arkiosk_unit_test(field_calibration_state_test SINGLE_THREADED SOURCES field/calibration_state_test.cpp LIBS arkiosk::field arkiosk::calib
  DEFINES ARKIOSK_SCENES_DIR="${PROJECT_SOURCE_DIR}/hil/scenes")
# The field menu's state machine (issue 8), without drawing or devices.
arkiosk_unit_test(field_menu_test SINGLE_THREADED SOURCES field/menu_test.cpp LIBS arkiosk::field)
arkiosk_unit_test(field_menu_events_test SINGLE_THREADED SOURCES field/menu_events_test.cpp LIBS arkiosk::field)
# systemd's notify protocol and the watchdog's rule (issue 10), against a socket of the test's own.
arkiosk_unit_test(runtime_service_notify_test SINGLE_THREADED SOURCES runtime/service_notify_test.cpp LIBS arkiosk::runtime)
# The field flows (issue 8) without devices, SIGKILL during saves included.
arkiosk_unit_test(field_flows_test SERIAL SOURCES field/field_calibration_test.cpp LIBS arkiosk::field arkiosk::calib)
# The menu drawn over the table scene at 1080p (llvmpipe): a screenshot of every screen in
# build/<preset>/artifacts/menu/, read back by tesseract and measured (cap height, contrast).
arkiosk_unit_test(field_menu_drawing_test SINGLE_THREADED SOURCES field/menu_drawing_test.cpp
  LIBS arkiosk::field arkiosk::render opencv_core opencv_imgcodecs opencv_imgproc TIMEOUT 600
  ENVIRONMENT "${ARKIOSK_LLVMPIPE_ASAN}"
  DEFINES ARKIOSK_SCENES_DIR="${PROJECT_SOURCE_DIR}/hil/scenes" ARKIOSK_MENU_ARTIFACTS="${CMAKE_BINARY_DIR}/artifacts/menu")

# Faults end to end against the real binary (issue 11; tests/faults/): a corrupt or torn
# calibration at start (set aside, the last good one put back, said on screen), SIGKILL
# inside saves (100 kills, never a torn document), and a full disk during a save (a tmpfs
# of its own: needs root, else skipped). Single-process file work: TSan has nothing to
# find.
if(NOT ARKIOSK_TSAN)
  add_test(NAME fault_killed_save
    COMMAND python3 "${CMAKE_CURRENT_SOURCE_DIR}/faults/killed_save_test.py" $<TARGET_FILE:arkiosk>
            "${CMAKE_CURRENT_SOURCE_DIR}/data/pivot")
  add_test(NAME fault_full_disk
    COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/faults/full_disk_test.sh" $<TARGET_FILE:arkiosk>
            "${CMAKE_CURRENT_SOURCE_DIR}/data/pivot")
  set_tests_properties(fault_killed_save fault_full_disk PROPERTIES TIMEOUT 600 SKIP_RETURN_CODE 77
    ENVIRONMENT "ASAN_OPTIONS=detect_leaks=0")
endif()
if(ARKIOSK_WITH_UMOCKDEV AND ARKIOSK_WITH_HIDAPI)
  add_test(NAME fault_corrupt_state
    COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/faults/corrupt_state_test.sh" $<TARGET_FILE:arkiosk> $<TARGET_FILE:arkiosk-emulate>
            "${CMAKE_CURRENT_SOURCE_DIR}/data/pivot" "${CMAKE_BINARY_DIR}/artifacts/faults")
  # The tracker unplugged 50 times (a cycle a second, two in the slower sanitizer builds),
  # 1 % of its reports corrupted, two camera stalls of 2 s.
  if(ARKIOSK_SANITIZE)
    set(_arkiosk_cycle_s 2.0)
  else()
    set(_arkiosk_cycle_s 1.0)
  endif()
  # Not in TSan: its render loop, a frame or more a second, misses in its log an unplug
  # shorter than a frame (49 of 50 logged in a fresh-clone run; the stream's own count was right).
  set(_arkiosk_fault_tests fault_corrupt_state)
  if(NOT ARKIOSK_TSAN)
    add_test(NAME fault_devices
      COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/faults/device_faults_test.sh" $<TARGET_FILE:arkiosk> $<TARGET_FILE:arkiosk-emulate>
              "${CMAKE_BINARY_DIR}/artifacts/faults/devices" 50 ${_arkiosk_cycle_s})
    list(APPEND _arkiosk_fault_tests fault_devices)
  endif()
  set_tests_properties(${_arkiosk_fault_tests} PROPERTIES TIMEOUT 400
    ENVIRONMENT "ASAN_OPTIONS=verify_asan_link_order=0:detect_leaks=0:abort_on_error=1;TSAN_OPTIONS=verify_interceptor_link_order=0:halt_on_error=1:suppressions=${CMAKE_CURRENT_SOURCE_DIR}/sanitizers/tsan.supp")
endif()

# In a build without a sanitizer, the tests that need one without (the ci build runs
# these alone: above).
if(NOT ARKIOSK_SANITIZE)
  include(full_speed_tests.cmake)
endif()
include(test_costs.cmake)

# Each unit test's target and module, one per line, for scripts/cross (which builds only
# the targets of the modules it runs).
get_property(_unit_tests GLOBAL PROPERTY ARKIOSK_UNIT_TESTS)
list(JOIN _unit_tests "\n" _unit_tests)
file(WRITE "${CMAKE_BINARY_DIR}/unit-tests.txt" "${_unit_tests}\n")
