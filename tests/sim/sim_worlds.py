"""A square walled room as a `World`, shared by the simulator tests."""

import numpy as np

from navtuner_cli.worlds.base import World


def room(obstacles=(), half=3.0, holes=None, start=(0.0, 0.0, 0.0), goal=(1.0, 1.0)):
    t = 0.1
    walls = np.array(
        [
            [-half, -half, half, -half + t],
            [-half, half - t, half, half],
            [-half, -half, -half + t, half],
            [half - t, -half, half, half],
        ]
    )
    w = World("room", (-half, -half, half, half), walls, list(obstacles), start, goal, 0, 0, 0)
    if holes is not None:
        w.holes = np.asarray(holes, float)
    return w
