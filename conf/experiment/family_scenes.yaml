# @package _global_
# The family tuners beyond the training maze: campus, sector and office at the
# full obstacle level with non-uniform spacing (as the study's evaluation), 100
# seeds each from 510000, which no other stage uses (the family's own ranges:
# training 30000-30299, evaluation in the training maze 500000-500999). The
# other maze layout, on the same seeds: experiment=family_maze1.
sweep:
  name: family_scenes
  axes:
    world: [campus, sector, office]
  seeds: 100
  seed_start: 510000
obstacles:
  placement: nonuniform
  fraction: 1.0
