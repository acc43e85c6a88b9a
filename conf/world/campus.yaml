# Campus analogue, ~36 m x 37 m: buildings, walkways, open areas with obstacle
# zones; 10 start and 10 goal poses (conf/world/data/campus.yaml).
name: campus
layout: 0
holes: null
max_obstacles: 500
data: campus.yaml
resolution: 0.05
