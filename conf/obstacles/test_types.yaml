# The study's test obstacles: boxes 0.3 m and 0.15 m, cylinders d = 0.3 m and
# 0.1 m, the type drawn per obstacle; non-uniform density as in evaluation.
count: null
fraction: 0.0
rho: 1.0
placement: nonuniform
regions: 5
types: [box_030, box_015, cylinder_d030, cylinder_d010]
strict: false
max_tries: 20000
clearance: 0.5
