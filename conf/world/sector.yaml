# Sector analogue, ~27 m x 28 m: obstacles within +-8.5 m x +-9.5 m, 7 poses
# (conf/world/data/sector.yaml).
name: sector
layout: 0
holes: null
max_obstacles: 200
data: sector.yaml
resolution: 0.05
