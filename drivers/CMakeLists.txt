add_subdirectory(tracker)
