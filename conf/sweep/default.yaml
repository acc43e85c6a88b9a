name: default
axes: {}
seeds: 1
seed_start: 0
