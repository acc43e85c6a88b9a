# Turtlebot 2-like URDF: two driven wheels and casters under pybullet physics.
mode: dynamic
