# The tracker's wire format (header-only), the firmware core built for the host (the
# emulated tracker in hil/ runs it; tests/firmware tests it), and the Cortex-M0+ image.
add_subdirectory(protocol)
add_subdirectory(core)
add_subdirectory(port/host)
add_subdirectory(port/cortex-m)
