# @package _global_
# A static search on BARN's 250 training worlds (every index but the test worlds
# 0, 6, ..., 294), one run each at seed 410000 (the training worlds' seeds start at
# 410000; the test protocol's are 400000-400009), as APPLR's tuning saw them:
#   navtuner tune-static experiment=barn_static static.space=7d static.name=barn_static_7d
# Each trial runs its setting on all 250 worlds (250 episodes); objective: SR, SPL
# breaking ties. The best setting is evaluated on the test worlds as a static tuner:
#   navtuner sweep experiment=barn tuner=static tuner.static_best=runs/barn_static_7d/static_best.json
defaults:
  - override /world: barn
sweep:
  name: barn_static  # the search names its studies' run folders itself
static:
  name: barn_static
  worlds: [barn]
  levels: [1.0]  # BARN has no random obstacles: every level is the same world, any one serves
  seeds: 1
  seed_start: 410000
  trials: 40
  batch: 8
  axes:
    world.index: [1, 2, 3, 4, 5, 7, 8, 9, 10, 11, 13, 14, 15, 16, 17, 19, 20, 21, 22, 23, 25, 26, 27, 28, 29, 31, 32, 33, 34, 35, 37, 38, 39, 40, 41, 43, 44, 45, 46, 47, 49, 50, 51, 52, 53, 55, 56, 57, 58, 59, 61, 62, 63, 64, 65, 67, 68, 69, 70, 71, 73, 74, 75, 76, 77, 79, 80, 81, 82, 83, 85, 86, 87, 88, 89, 91, 92, 93, 94, 95, 97, 98, 99, 100, 101, 103, 104, 105, 106, 107, 109, 110, 111, 112, 113, 115, 116, 117, 118, 119, 121, 122, 123, 124, 125, 127, 128, 129, 130, 131, 133, 134, 135, 136, 137, 139, 140, 141, 142, 143, 145, 146, 147, 148, 149, 151, 152, 153, 154, 155, 157, 158, 159, 160, 161, 163, 164, 165, 166, 167, 169, 170, 171, 172, 173, 175, 176, 177, 178, 179, 181, 182, 183, 184, 185, 187, 188, 189, 190, 191, 193, 194, 195, 196, 197, 199, 200, 201, 202, 203, 205, 206, 207, 208, 209, 211, 212, 213, 214, 215, 217, 218, 219, 220, 221, 223, 224, 225, 226, 227, 229, 230, 231, 232, 233, 235, 236, 237, 238, 239, 241, 242, 243, 244, 245, 247, 248, 249, 250, 251, 253, 254, 255, 256, 257, 259, 260, 261, 262, 263, 265, 266, 267, 268, 269, 271, 272, 273, 274, 275, 277, 278, 279, 280, 281, 283, 284, 285, 286, 287, 289, 290, 291, 292, 293, 295, 296, 297, 298, 299]
