add_subdirectory(tracker)
add_subdirectory(display)
