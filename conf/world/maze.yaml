# 20 m x 20 m walled room with a seeded maze of 0.5 m wall blocks.
# layout selects the walls (0 = training maze); holes: null = from obstacles.rho
# (none at 0.75 m, more as rho grows), or a fraction of the removable wall blocks.
name: maze
layout: 0
size: 20.0
block: 0.5
maze_cells: 7
holes: null
max_obstacles: 200
data: ""
resolution: 0.05
