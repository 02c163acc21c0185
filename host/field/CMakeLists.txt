# The room for calibration in the field: the menu, its drawing, the flows and the
# calibration restored from the state store (field/field.hpp).
arkiosk_module(field KIND field
  SOURCES
    src/menu.cpp
    src/menu_view.cpp
    src/menu_drawing.cpp
    src/menu_events.cpp
    src/field_calibration.cpp
    src/calibration_state.cpp
  MODULES core calib world render control gpio)
