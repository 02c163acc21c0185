# Benchmarks print figures (medians, and a ratio to a baseline run in the same process);
# they never pass or fail on time. Run: build/default/bench/core_bench
add_executable(core_bench core_bench.cpp bench_main.cpp)
target_link_libraries(core_bench PRIVATE arkiosk::core benchmark::benchmark opencv_core
                      opencv_calib3d arkiosk_project_options)

add_executable(tracker_bench tracker_bench.cpp bench_main.cpp)
target_link_libraries(tracker_bench PRIVATE arkiosk::tracker benchmark::benchmark
                      arkiosk_project_options)
if(ARKIOSK_WITH_UMOCKDEV AND ARKIOSK_WITH_HIDAPI)
  add_executable(tracker_pipeline_bench tracker_pipeline_bench.cpp)
  target_link_libraries(tracker_pipeline_bench PRIVATE arkiosk::hil arkiosk::tracker
                        arkiosk_project_options)
endif()

# Each calibration solve next to OpenCV's on the same data (see the file's comment).
add_executable(calib_bench calib_bench.cpp bench_main.cpp)
target_link_libraries(calib_bench PRIVATE arkiosk::calib benchmark::benchmark opencv_core
                      opencv_calib3d arkiosk_project_options)
target_compile_definitions(calib_bench PRIVATE ARKIOSK_PIVOT_DATA="${PROJECT_SOURCE_DIR}/tests/data/pivot")

# Frame cost of the compositor per mode and size; baseline is camera passthrough.
add_executable(render_bench render_bench.cpp bench_main.cpp)
target_link_libraries(render_bench PRIVATE arkiosk::render benchmark::benchmark arkiosk_project_options)

# Stereo depth on the Aloe pair: semi-global matching next to block matching, with the
# share of bad pixels against the ground truth.
add_executable(world_bench world_bench.cpp bench_main.cpp)
target_link_libraries(world_bench PRIVATE arkiosk::world benchmark::benchmark opencv_core opencv_calib3d
                      opencv_imgcodecs opencv_imgproc arkiosk_project_options)

# The real-time loop's period jitter at 1 kHz, idle and with a core loaded by stress-ng.
add_executable(rt_bench rt_bench.cpp)
target_link_libraries(rt_bench PRIVATE arkiosk::core arkiosk_project_options)

# Depth collision: vertex tests per second per core (bounding box, vertices, hierarchy)
# and the time to settle a 10k-vertex object on a 1280x720 depth map.
add_executable(physics_bench physics_bench.cpp bench_main.cpp)
target_link_libraries(physics_bench PRIVATE arkiosk::physics benchmark::benchmark arkiosk_project_options)
target_include_directories(physics_bench PRIVATE "${PROJECT_SOURCE_DIR}/tests/physics")

# One pointer sample of manipulation on the wall scene (Fig. 6.1), free and blocked,
# beside the paper's single test of the new pose.
add_executable(manipulation_bench manipulation_bench.cpp bench_main.cpp)
target_link_libraries(manipulation_bench PRIVATE arkiosk::control benchmark::benchmark arkiosk_project_options)
target_compile_definitions(manipulation_bench PRIVATE ARKIOSK_BENCH_SCENES="${PROJECT_SOURCE_DIR}/hil/scenes")

# End to end: an emulated tracker report to the first frame that shows its object pose
# (the real hidapi, the reader thread, the real-time loop, the compositor), p50/p99.
if(ARKIOSK_WITH_UMOCKDEV AND ARKIOSK_WITH_HIDAPI)
  add_executable(end_to_end_latency_bench end_to_end_latency_bench.cpp)
  target_link_libraries(end_to_end_latency_bench PRIVATE arkiosk::hil arkiosk::control arkiosk::render arkiosk::tracker
                        arkiosk_project_options)
  target_compile_definitions(end_to_end_latency_bench PRIVATE ARKIOSK_BENCH_SCENES="${PROJECT_SOURCE_DIR}/hil/scenes")
endif()

# Every bench runs once in the tests in a smoke mode (seconds each), so none rots: it
# prints its figures and asserts none of them (a figure is judged by a person, from a
# full run on a quiet machine; docs/testing.md, "Benchmarks"). Not in the sanitizer
# builds, which build no benches.
if(ARKIOSK_BUILD_TESTS)
  set(_arkiosk_gbench_smoke --benchmark_repetitions=1 --benchmark_min_time=0.01)
  foreach(_bench core_bench tracker_bench calib_bench render_bench world_bench physics_bench manipulation_bench)
    add_test(NAME bench_smoke_${_bench} COMMAND ${_bench} ${_arkiosk_gbench_smoke})
  endforeach()
  add_test(NAME bench_smoke_rt_bench COMMAND rt_bench 0.5)
  set(_arkiosk_smoke_benches bench_smoke_rt_bench)
  if(ARKIOSK_WITH_UMOCKDEV AND ARKIOSK_WITH_HIDAPI)
    add_test(NAME bench_smoke_tracker_pipeline_bench COMMAND umockdev-wrapper $<TARGET_FILE:tracker_pipeline_bench> 1)
    add_test(NAME bench_smoke_end_to_end_latency_bench COMMAND umockdev-wrapper $<TARGET_FILE:end_to_end_latency_bench> 1)
    add_test(NAME bench_smoke_soak COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/soak.sh" 0.25 "${CMAKE_BINARY_DIR}")
    set_tests_properties(bench_smoke_soak PROPERTIES
      ENVIRONMENT "SOAK_OUT=${CMAKE_BINARY_DIR}/artifacts/soak;SAMPLE_S=1;DROP_EVERY_S=6")
    list(APPEND _arkiosk_smoke_benches bench_smoke_tracker_pipeline_bench bench_smoke_end_to_end_latency_bench
         bench_smoke_soak)
  endif()
  # These keep real time (a 1 kHz loop, the emulated tracker, the appliance): alone.
  set_tests_properties(${_arkiosk_smoke_benches} PROPERTIES RUN_SERIAL TRUE TIMEOUT 120)
endif()
