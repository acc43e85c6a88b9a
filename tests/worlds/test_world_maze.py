"""Maze walls, layouts and holes."""

import numpy as np
import pytest

from navtuner_cli.errors import NavTunerError
from navtuner_cli.spec import ObstacleSpec, WorldSpec
from navtuner_cli.worlds.build import build_world
from navtuner_cli.worlds.maze import cell_widths, maze_blocks, merge_blocks


def test_cell_widths_fill_the_interior():
    w = cell_widths(38, 7)
    assert w.tolist() == [5, 4, 5, 4, 5, 4, 5]
    assert w.sum() + 6 == 38


def test_walls_lie_on_the_block_grid_and_enclose_the_room():
    w = build_world(WorldSpec(), ObstacleSpec(), seed=0)
    assert w.bounds == (-10.0, -10.0, 10.0, 10.0)
    assert np.allclose(w.walls / 0.5, np.round(w.walls / 0.5))
    occ = w.occupancy(0.5, obstacles=False).data
    assert occ.shape == (40, 40)
    assert occ[0].all() and occ[-1].all() and occ[:, 0].all() and occ[:, -1].all()
    assert not occ[1:-1, 1:-1].all()


def test_merged_rectangles_cover_exactly_the_blocks():
    blocks = maze_blocks(20.0, 0.5, 7, 0)
    rects = merge_blocks(blocks.wall, blocks.origin, blocks.block)
    cover = np.zeros_like(blocks.wall, dtype=int)
    for x0, y0, x1, y1 in ((rects + 10.0) / 0.5).round().astype(int):
        cover[y0:y1, x0:x1] += 1
    assert (cover == blocks.wall).all()  # no gaps, no overlaps


def test_perfect_maze_has_one_passage_per_spanning_tree_edge():
    blocks = maze_blocks(20.0, 0.5, 7, 0)
    # Removable = wall segment blocks; a 7x7 perfect maze keeps 84 - 48 = 36 segments.
    seg_blocks = blocks.removable.sum()
    assert 36 * 4 <= seg_blocks <= 36 * 5


def test_layouts_differ_pairwise_and_ignore_the_episode_seed():
    walls = [maze_blocks(20.0, 0.5, 7, k).wall for k in range(4)]
    for i in range(4):
        for j in range(i + 1, 4):
            assert (walls[i] != walls[j]).any()
    a = build_world(WorldSpec(layout=2), ObstacleSpec(count=20), seed=1)
    b = build_world(WorldSpec(layout=2), ObstacleSpec(count=20), seed=7)
    assert np.array_equal(a.walls, b.walls)


def test_no_holes_at_dense_spacing_and_more_as_rho_grows():
    counts = []
    for rho in (0.75, 1.0, 1.25, 1.5):
        w = build_world(WorldSpec(), ObstacleSpec(count=30, rho=rho), seed=3)
        counts.append(len(w.holes))
    assert counts[0] == 0
    assert 0 < counts[1] < counts[2] < counts[3]


def test_holes_are_on_the_known_map_but_not_the_true_map():
    w = build_world(WorldSpec(), ObstacleSpec(count=10, rho=1.5), seed=3)
    assert len(w.holes) > 0
    known = w.occupancy(0.05, obstacles=False)
    true = w.occupancy(0.05, obstacles=True)
    cx = 0.5 * (w.holes[:, 0] + w.holes[:, 2])
    cy = 0.5 * (w.holes[:, 1] + w.holes[:, 3])
    iy, ix = known.world_to_cell(cx, cy)
    assert known.data[iy, ix].all()
    assert not true.data[iy, ix].any()
    # Every hole is a block of the known walls, never of the outer wall.
    assert np.all(np.abs(w.holes) < 9.5 + 1e-9)
    # True walls = known walls minus holes, in area.
    area = lambda r: float(((r[:, 2] - r[:, 0]) * (r[:, 3] - r[:, 1])).sum())  # noqa: E731
    assert area(w.true_walls) == pytest.approx(area(w.walls) - 0.25 * len(w.holes))


def test_explicit_hole_fraction_and_none_without_obstacles():
    assert len(build_world(WorldSpec(), ObstacleSpec(count=0, rho=1.5), seed=0).holes) == 0
    n_removable = int(maze_blocks(20.0, 0.5, 7, 0).removable.sum())
    w = build_world(WorldSpec(holes=0.5), ObstacleSpec(count=0), seed=0)
    assert len(w.holes) == round(0.5 * n_removable)


def test_bad_maze_settings_are_user_errors():
    with pytest.raises(NavTunerError, match="layout"):
        build_world(WorldSpec(layout=-1), ObstacleSpec(), seed=0)
    with pytest.raises(NavTunerError, match="holes"):
        build_world(WorldSpec(holes=1.5), ObstacleSpec(), seed=0)
