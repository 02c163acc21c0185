add_subdirectory(tracker)
add_subdirectory(display)
add_subdirectory(camera)
add_subdirectory(gpio)
