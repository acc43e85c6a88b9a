# Random obstacles: none by default. Set count or fraction (of world.max_obstacles).
count: null
fraction: 0.0
rho: 1.0
placement: uniform
regions: 5
types: [cylinder_r015]
strict: false
max_tries: 20000
clearance: 0.5
