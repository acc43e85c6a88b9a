# @package _global_
# The family tuners in the maze's other layout (layout 1; the training maze is
# layout 0) at the full obstacle level with non-uniform spacing, on the seeds of
# experiment=family_scenes (100 from 510000).
sweep:
  name: family_maze1
  axes:
    world.layout: [1]
  seeds: 100
  seed_start: 510000
world:
  layout: 1
obstacles:
  placement: nonuniform
  fraction: 1.0
