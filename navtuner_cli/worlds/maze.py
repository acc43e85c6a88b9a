"""The training maze: a seeded perfect maze drawn in 0.5 m wall blocks, and its holes.

The room (`size` x `size`) is a square grid of blocks with a one-block outer
wall. Inside, `maze_cells` x `maze_cells` maze cells are separated by one-block
walls; cell widths are as equal as the block count allows (a 20 m room of
0.5 m blocks: 38 interior blocks = 7 cells of 5, 4, 5, 4, 5, 4, 5 blocks plus 6
wall lines, i.e. 2.0-2.5 m corridors). Posts at wall crossings always stand;
the segments between posts are carved by a recursive backtracker seeded from
the layout number alone, so a layout is the same for every episode seed.

Holes are segment blocks (never posts or the outer wall): removing one opens a
0.5 m gap through a wall, a shortcut the known map does not show.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from navtuner_cli.errors import NavTunerError

# Entropy tag that keeps the layout stream apart from every episode stream.
_LAYOUT_TAG = 0x6D617A65  # "maze"

# Fraction of removable blocks turned into holes for each rho [m]: walls are
# solid at the densest spacing and open up as obstacles get sparser.
HOLE_FRACTION: dict[float, float] = {0.75: 0.0, 1.0: 0.05, 1.25: 0.10, 1.5: 0.15}


@dataclass
class MazeBlocks:
    wall: np.ndarray  # (n, n) bool, [iy, ix]: block is a wall in the known map
    removable: np.ndarray  # (n, n) bool: wall block that may become a hole
    origin: tuple[float, float]  # lower-left corner of block (0, 0) [m]
    block: float  # block side [m]

    def rect(self, iy, ix) -> np.ndarray:
        """(N, 4) rectangles of blocks (iy, ix)."""
        iy = np.asarray(iy, dtype=float)
        ix = np.asarray(ix, dtype=float)
        x0 = self.origin[0] + ix * self.block
        y0 = self.origin[1] + iy * self.block
        return np.stack([x0, y0, x0 + self.block, y0 + self.block], axis=-1).reshape(-1, 4)

    def centres(self, mask: np.ndarray) -> np.ndarray:
        iy, ix = np.nonzero(mask)
        return np.stack(
            [
                self.origin[0] + (ix + 0.5) * self.block,
                self.origin[1] + (iy + 0.5) * self.block,
            ],
            axis=-1,
        )


def cell_widths(interior_blocks: int, cells: int) -> np.ndarray:
    """Widths [blocks] of `cells` maze cells separated by one-block walls."""
    total = interior_blocks - (cells - 1)
    base, extra = divmod(total, cells)
    widths = np.full(cells, base, dtype=np.int64)
    if extra:
        widths[np.round(np.linspace(0, cells - 1, extra)).astype(np.int64)] += 1
    return widths


def carve(cells: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """Recursive backtracker (iterative). Returns open passages:
    `east[r, c]` between (r, c) and (r, c+1), `north[r, c]` between (r, c) and (r+1, c)."""
    east = np.zeros((cells, cells - 1), dtype=bool)
    north = np.zeros((cells - 1, cells), dtype=bool)
    visited = np.zeros((cells, cells), dtype=bool)
    r0, c0 = (int(v) for v in rng.integers(0, cells, size=2))
    stack = [(r0, c0)]
    visited[r0, c0] = True
    steps = ((0, 1), (1, 0), (0, -1), (-1, 0))
    while stack:
        r, c = stack[-1]
        options = [
            (r + dr, c + dc)
            for dr, dc in steps
            if 0 <= r + dr < cells and 0 <= c + dc < cells and not visited[r + dr, c + dc]
        ]
        if not options:
            stack.pop()
            continue
        nr, nc = options[int(rng.integers(len(options)))]
        if nr == r:
            east[r, min(c, nc)] = True
        else:
            north[min(r, nr), c] = True
        visited[nr, nc] = True
        stack.append((nr, nc))
    return east, north


def maze_blocks(size: float, block: float, cells: int, layout: int) -> MazeBlocks:
    n = int(round(size / block))
    if n < 3 or abs(n * block - size) > 1e-6:
        raise NavTunerError(
            f"world.size={size} is not a whole number of world.block={block} blocks"
        )
    if cells < 1:
        raise NavTunerError(f"world.maze_cells must be >= 1, got {cells}")
    if layout < 0:
        raise NavTunerError(f"world.layout must be >= 0, got {layout}")
    widths = cell_widths(n - 2, cells)
    if widths.min() * block < 1.0:
        raise NavTunerError(
            f"world.maze_cells={cells} leaves corridors narrower than 1 m in a {size} m maze"
        )
    rng = np.random.default_rng(np.random.SeedSequence([_LAYOUT_TAG, int(layout)]))
    east, north = carve(cells, rng)

    starts = 1 + np.concatenate([[0], np.cumsum(widths[:-1] + 1)])  # first block of each cell
    ends = starts + widths  # one past the last block; wall lines sit at ends[:-1]
    wall = np.ones((n, n), dtype=bool)
    segment = np.zeros((n, n), dtype=bool)
    for r in range(cells):
        for c in range(cells):
            wall[starts[r] : ends[r], starts[c] : ends[c]] = False
    for r in range(cells):
        for c in range(cells - 1):
            rows, col = slice(starts[r], ends[r]), ends[c]
            segment[rows, col] = True
            if east[r, c]:
                wall[rows, col] = False
    for r in range(cells - 1):
        for c in range(cells):
            row, cols = ends[r], slice(starts[c], ends[c])
            segment[row, cols] = True
            if north[r, c]:
                wall[row, cols] = False
    half = 0.5 * size
    return MazeBlocks(wall=wall, removable=wall & segment, origin=(-half, -half), block=block)


def merge_blocks(mask: np.ndarray, origin, block: float) -> np.ndarray:
    """Cover a block mask with few axis-aligned rectangles: horizontal runs per
    row, then identical runs of consecutive rows stacked into one rectangle,
    ordered by (first row, first column)."""
    a = _stacked_runs(np.ascontiguousarray(mask, dtype=np.bool_)).astype(float)
    return np.column_stack(
        [
            origin[0] + a[:, 0] * block,
            origin[1] + a[:, 1] * block,
            origin[0] + a[:, 2] * block,
            origin[1] + a[:, 3] * block,
        ]
    )


@njit(cache=True)
def _is_run(mask, iy, x0, x1):
    """Whether columns [x0, x1) of row iy are a maximal run of True."""
    nx = mask.shape[1]
    if (x0 > 0 and mask[iy, x0 - 1]) or (x1 < nx and mask[iy, x1]):
        return False
    for x in range(x0, x1):
        if not mask[iy, x]:
            return False
    return True


@njit(cache=True)
def _stacked_runs(mask):
    """(K, 4) int64 x0, y0, x1, y1 in blocks: each maximal row run, stacked over the
    following rows that hold the identical run; row-major order of the first row."""
    ny, nx = mask.shape
    out = np.empty((ny * nx, 4), dtype=np.int64)
    k = 0
    for iy in range(ny):
        x = np.int64(0)  # not a literal: one compiled _is_run
        while x < nx:
            if not mask[iy, x]:
                x += 1
                continue
            x1 = x
            while x1 < nx and mask[iy, x1]:
                x1 += 1
            if iy == 0 or not _is_run(mask, iy - 1, x, x1):  # else the run above continues
                y1 = iy + 1
                while y1 < ny and _is_run(mask, y1, x, x1):
                    y1 += 1
                out[k, 0], out[k, 1], out[k, 2], out[k, 3] = x, iy, x1, y1
                k += 1
            x = x1
    return out[:k]


def choose_holes(
    blocks: MazeBlocks,
    fraction_at,
    rng: np.random.Generator,
    region_of=None,
) -> np.ndarray:
    """Pick hole blocks: in each group of removable blocks (one group, or one per
    density region via `region_of(x, y) -> int`), round(fraction * count) of them,
    with `fraction_at(group)` the group's hole fraction. Returns an (n, n) mask."""
    iy, ix = np.nonzero(blocks.removable)
    centres = blocks.centres(blocks.removable)
    groups = (
        np.zeros(len(iy), dtype=np.int64)
        if region_of is None
        else np.asarray(region_of(centres[:, 0], centres[:, 1]), dtype=np.int64)
    )
    holes = np.zeros_like(blocks.removable)
    for g in np.unique(groups):
        members = np.flatnonzero(groups == g)
        k = int(round(float(fraction_at(int(g))) * len(members)))
        if k <= 0:
            continue
        pick = rng.choice(members, size=min(k, len(members)), replace=False)
        holes[iy[pick], ix[pick]] = True
    return holes
