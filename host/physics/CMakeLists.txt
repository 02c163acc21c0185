# Depth-based collision (point sets, the swept check, bisection to the contact) and
# gravity settling (paper, 6.1 and 6.2), behind a CollisionWorld interface that a
# model-based world can implement too.
arkiosk_module(physics KIND physics
  SOURCES
    src/point_set.cpp
    src/depth_collision.cpp
    src/depth_motion.cpp
    src/collision_world.cpp
    src/gravity.cpp
    src/model_world.cpp
  MODULES core
  PRIVATE_LIBS fcl)
