"""Occupancy grids shared by worlds (rasterisation) and nav (costmaps, planners).

Convention: `data[iy, ix]`, row = y, column = x; cell (iy, ix) covers
[x0 + ix*res, x0 + (ix+1)*res) x [y0 + iy*res, y0 + (iy+1)*res).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class Grid:
    data: np.ndarray  # (ny, nx); bool occupancy or float/uint8 cost
    origin: tuple[float, float]  # world coordinates of the lower-left corner [m]
    resolution: float  # cell side [m]

    @property
    def shape(self) -> tuple[int, int]:
        return self.data.shape

    def world_to_cell(self, x, y):
        """(iy, ix) integer cell indices of world points (not clipped)."""
        ix = np.floor((np.asarray(x) - self.origin[0]) / self.resolution).astype(np.int64)
        iy = np.floor((np.asarray(y) - self.origin[1]) / self.resolution).astype(np.int64)
        return iy, ix

    def cell_to_world(self, iy, ix):
        """World coordinates of cell centres."""
        x = self.origin[0] + (np.asarray(ix) + 0.5) * self.resolution
        y = self.origin[1] + (np.asarray(iy) + 0.5) * self.resolution
        return x, y

    def inside(self, iy, ix):
        iy, ix = np.asarray(iy), np.asarray(ix)
        return (iy >= 0) & (iy < self.data.shape[0]) & (ix >= 0) & (ix < self.data.shape[1])
