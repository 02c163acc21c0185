# The room that moves the virtual objects: the pointer's manipulation, the real-time
# loop, drops under gravity, and a scene seen by host/physics (control/control.hpp).
arkiosk_module(control KIND control
  SOURCES
    src/manipulation.cpp
    src/realtime_loop.cpp
    src/scene_physics.cpp
    src/drop.cpp
    src/interaction.cpp
    src/prediction.cpp
  MODULES core world render physics tracker)
