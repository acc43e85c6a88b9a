# Office floor analogue, ~92 m x 65.5 m: rooms and corridors, 8 poses, the goal
# one of the 3 poses nearest the start (conf/world/data/office.yaml).
name: office
layout: 0
holes: null
max_obstacles: 500
data: office.yaml
resolution: 0.1
