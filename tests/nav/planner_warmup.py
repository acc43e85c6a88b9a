"""Compile (or load from numba's cache) every kernel of the nav planning stack once, on
a tiny grid, so that the first test of a module does not pay for it inside its own
timing or assertions."""

from __future__ import annotations

import numpy as np

from navtuner_cli.nav.costmap import Costmap
from navtuner_cli.nav.global_planner import GlobalPlanner, grid_shortest_path
from navtuner_cli.nav.reference import reference_path
from navtuner_cli.worlds.grid import Grid


def warmup():
    """Compile (or load from cache) every numba kernel of the nav planning stack."""
    data = np.zeros((12, 12), dtype=bool)
    data[0, :] = True
    data[5, 2:9] = True
    grid = Grid(data=data, origin=(0.0, 0.0), resolution=0.1)
    cm = Costmap(grid, robot_radius=0.1, inflation_radius=0.3)
    planner = GlobalPlanner(cm, (0.55, 1.05))
    planner.plan((0.55, 0.25))
    cm.update((0.55, 0.25, np.pi / 2), np.array([0.3, 9.0]), np.array([0.0, 0.1]), 1.0)
    cm.set_cells([[5, 3]], False)
    planner.plan((0.55, 0.15))
    planner.cost_to_go([[0.55, 0.15], [-1.0, 0.0]])
    grid_shortest_path(cm.cost, (3, 3), (8, 3), 0.1)
    reference_path(grid, (0.55, 0.25), (0.55, 1.05), 0.1)
