# Fuzz targets for the parsers. With ARKIOSK_FUZZ (the `fuzz` preset, clang) they are
# libFuzzer binaries; otherwise a replay driver runs the seed corpus plus deterministic
# mutations as an ordinary test, so every build (asan-ubsan included) exercises them.
set(fuzz_targets config state_document calibration_state tracker_report tracker_recording calib_inputs render_files gltf
    shared_frames target_views webcam_frames)
if(ARKIOSK_WITH_UMOCKDEV)
  list(APPEND fuzz_targets trajectory)
endif()
set(fuzz_libs_config arkiosk::app)
set(fuzz_libs_state_document arkiosk::core)
set(fuzz_libs_calibration_state arkiosk::calib)
set(fuzz_libs_tracker_report arkiosk::tracker)
set(fuzz_libs_tracker_recording arkiosk::tracker)
set(fuzz_libs_calib_inputs arkiosk::calib)
set(fuzz_libs_render_files arkiosk::render)
set(fuzz_libs_gltf arkiosk::render)
set(fuzz_libs_shared_frames arkiosk::camera)
set(fuzz_libs_webcam_frames arkiosk::camera)
set(fuzz_libs_trajectory arkiosk::hil)
set(fuzz_libs_target_views arkiosk::hil_camera)

foreach(target IN LISTS fuzz_targets)
  add_executable(fuzz_${target} fuzz_${target}.cpp)
  target_link_libraries(fuzz_${target} PRIVATE ${fuzz_libs_${target}} arkiosk_project_options)
  if(ARKIOSK_FUZZ)
    target_compile_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
    target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
  else()
    target_sources(fuzz_${target} PRIVATE replay_main.cpp)
    add_test(NAME fuzz_${target}_replay
             COMMAND fuzz_${target} "${CMAKE_CURRENT_SOURCE_DIR}/corpus/${target}" 20000)
    set_tests_properties(fuzz_${target}_replay PROPERTIES TIMEOUT 300)
  endif()
endforeach()
