# Turtlebot 2-like URDF: two driven wheels and casters under pybullet physics,
# driven by wheel velocity motors; (v, w) limits as in kinematic mode.
mode: dynamic
wheel_radius: 0.035
wheel_separation: 0.23
mass: 6.3
