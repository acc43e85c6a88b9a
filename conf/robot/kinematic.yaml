# Turtlebot 2, unicycle kinematics with velocity and acceleration limits.
mode: kinematic
