# Benchmarks print figures (medians, and a ratio to a baseline run in the same process);
# they never pass or fail on time. Run: build/default/bench/core_bench
add_executable(core_bench core_bench.cpp bench_main.cpp)
target_link_libraries(core_bench PRIVATE arkiosk::core benchmark::benchmark opencv_core
                      opencv_calib3d arkiosk_project_options)
