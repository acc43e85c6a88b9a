# Turtlebot 2, unicycle kinematics with velocity and acceleration limits,
# integrated at robot.dt; contacts with the world end the episode.
mode: kinematic
