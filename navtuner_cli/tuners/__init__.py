"""Tuners: choose the planner parameters online from what the robot senses."""
