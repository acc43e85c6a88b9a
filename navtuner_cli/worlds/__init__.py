"""World geometry: walls (the known map), random obstacles, start and goal.

Pure geometry and numpy; nothing here knows about pybullet.
"""
