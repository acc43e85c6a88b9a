"""pybullet simulation of a Turtlebot 2 with a Kinect-like depth sensor."""
