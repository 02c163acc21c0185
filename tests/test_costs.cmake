# The process-level tests and the HIL cases run the appliance, its emulated devices or
# a display, and run side by side, two at a time on two cores: each holds with one core
# kept busy beside it, which is all a neighbour can take (docs/testing.md, "Strict": the
# stress-ng runs). The longest start first, so that a fresh clone (no CTestCostData.txt
# yet) does not end on one of them alone: COST is its seconds in the slowest build.
set(_arkiosk_long_tests fault_devices=127 hil_scenario_field_camera=46 hil_scenario_moving_camera=40
    fault_killed_save=51 hil_scenario_field_registration=33 app_render_cli=29 hil_service_notify=25
    hil_tracker_cli=22 hil_field_cli=22 hil_run_cli=20 hil_scenario_carried_object=24 app_cli=44
    app_camera_cli=30 app_run_modes=40 hil_scenario_field_pointer=20 hil_demo_cli=19 hil_vm_boot=20)
get_property(_arkiosk_tests DIRECTORY "${CMAKE_CURRENT_SOURCE_DIR}" PROPERTY TESTS)
foreach(_entry IN LISTS _arkiosk_long_tests)
  string(REPLACE "=" ";" _entry "${_entry}")
  list(GET _entry 0 _test)
  list(GET _entry 1 _cost)
  if(_test IN_LIST _arkiosk_tests)
    set_tests_properties(${_test} PROPERTIES COST ${_cost})
  endif()
endforeach()
