# Non-uniform density: 5 x 5 regions, each with its own rho drawn from
# {0.75, 1.0, 1.25, 1.5} m (the study's evaluation setting).
count: null
fraction: 0.0
rho: 1.0
placement: nonuniform
regions: 5
types: [cylinder_r015]
strict: false
max_tries: 20000
clearance: 0.5
