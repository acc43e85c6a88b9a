"""Compiled obstacle placement: the same obstacles and generator use as the plain rule."""

import hashlib

import numpy as np
import pytest

from navtuner_cli.spec import ObstacleSpec, WorldSpec
from navtuner_cli.worlds.base import OBSTACLE_TYPES, Obstacle
from navtuner_cli.worlds.build import build_world
from navtuner_cli.worlds.obstacles import _BATCH, _clears, _Sampler, region_index

TYPES = ["box_030", "box_015", "cylinder_d030", "cylinder_d010"]
BOUNDS = (-4.0, -4.0, 4.0, 4.0)
AREA = (-3.5, -3.5, 3.5, 3.5)
WALLS = np.array([[-4.0, -4.0, 4.0, -3.6], [-4.0, 3.6, 4.0, 4.0], [-1.0, -0.2, 2.0, 0.2]])
ZONES = np.array([[-3.6, -3.6, 3.6, 3.6]])
RHO = np.array([[0.75, 1.5, 1.0], [1.25, 0.75, 1.5], [1.0, 1.25, 0.75]])
KEEP_OUT = [(-2.5, -2.5), (2.4, 2.6)]


def _reference_fill(s: _Sampler, region, quota, rng, placed) -> int:
    """The rule stated plainly: candidates drawn as `fill` draws them, one at a time,
    each taken iff it lies in the region, keeps clearance + radius from the keep-out
    points and min(rho_a, rho_b) from every obstacle placed so far (all of them)."""
    pools = [
        c if region < 0 else c[r == region] for c, r in zip(s.cells, s.cell_region, strict=True)
    ]
    usable = [k for k, p in enumerate(pools) if len(p)]
    if not usable or quota <= 0:
        return 0
    radii = [Obstacle(t, 0.0, 0.0, OBSTACLE_TYPES[t][1]).radius for t in s.types]
    nx, res, flat = s.grid.data.shape[1], s.grid.resolution, s.rho_regions.ravel()
    count, tries, budget = 0, 0, int(s.spec.max_tries)
    while count < quota and tries < budget:
        b = min(_BATCH, budget - tries)
        tries += b
        if len(usable) == 1:
            t = np.full(b, usable[0])
        else:
            t = np.asarray(usable)[rng.integers(0, len(usable), size=b)]
        cell = np.empty(b, dtype=np.int64)
        for k in usable:
            sel = t == k
            cell[sel] = pools[k][rng.integers(0, len(pools[k]), size=int(sel.sum()))]
        off = rng.random((b, 2))
        x = s.grid.origin[0] + (cell % nx + off[:, 0]) * res
        y = s.grid.origin[1] + (cell // nx + off[:, 1]) * res
        reg = region_index(x, y, s.area, s.rho_regions.shape)
        for i in range(b):
            if reg[i] < 0 or (region >= 0 and reg[i] != region):
                continue
            rho = flat[reg[i]]
            ko = s.keep_out
            if (np.hypot(x[i] - ko[:, 0], y[i] - ko[:, 1]) < s.spec.clearance + radii[t[i]]).any():
                continue
            if placed:
                p = np.array(placed)
                if (np.hypot(x[i] - p[:, 0], y[i] - p[:, 1]) < np.minimum(rho, p[:, 2])).any():
                    continue
            placed.append((x[i], y[i], rho, t[i]))
            count += 1
            if count >= quota:
                break
    return count


def _pair(types, max_tries):
    spec = ObstacleSpec(types=types, max_tries=max_tries, clearance=0.6)
    return [_Sampler(spec, BOUNDS, WALLS, ZONES, AREA, RHO, KEEP_OUT) for _ in range(2)]


@pytest.mark.parametrize("types", [TYPES, ["cylinder_r015"]])
def test_fill_matches_the_plain_sequential_rule_and_its_draws(types):
    fast, plain = _pair(types, max_tries=1500)
    rng_fast, rng_plain = np.random.default_rng(42), np.random.default_rng(42)
    placed = []
    # Saturating quotas (budget runs out), small ones (stop inside a batch), an empty one.
    for region, quota in [(4, 40), (0, 3), (1, 40), (8, 1), (2, 0), (3, 40), (5, 2), (7, 40)]:
        got = fast.fill(region, quota, rng_fast)
        assert got == _reference_fill(plain, region, quota, rng_plain, placed)
        assert rng_fast.bit_generator.state == rng_plain.bit_generator.state
        assert got == quota if quota < 10 else 0 < got < quota
    ref = np.array(placed)
    assert fast.n == len(ref) > 20
    assert np.array_equal(fast.px[: fast.n], ref[:, 0])
    assert np.array_equal(fast.py[: fast.n], ref[:, 1])
    assert np.array_equal(fast.prho[: fast.n], ref[:, 2])
    assert np.array_equal(fast.ptype[: fast.n], ref[:, 3].astype(np.int64))
    assert len(np.unique(fast.ptype[: fast.n])) == len(types)


def test_fill_anywhere_matches_the_plain_rule():
    fast, plain = _pair(TYPES, max_tries=3000)
    rng_fast, rng_plain = np.random.default_rng(5), np.random.default_rng(5)
    placed = []
    got = fast.fill(-1, 200, rng_fast)
    assert got == _reference_fill(plain, -1, 200, rng_plain, placed) == fast.n
    assert 20 < got < 200  # the budget ran out: every later try was a rejection
    assert rng_fast.bit_generator.state == rng_plain.bit_generator.state
    assert np.array_equal(np.c_[fast.px[:got], fast.py[:got]], np.array(placed)[:, :2])


def test_clears_is_hypot_at_least_m_even_at_ties():
    rng = np.random.default_rng(0)
    dx, dy = rng.uniform(-2, 2, 4000), rng.uniform(-2, 2, 4000)
    dx[:100] = 0.0  # axis-aligned pairs: hypot is |dy| exactly
    d = np.hypot(dx, dy)
    for m in (d, np.nextafter(d, np.inf), np.nextafter(d, 0.0), d * (1 + 1e-9), d * (1 - 1e-9)):
        got = np.array([_clears(a, b, c) for a, b, c in zip(dx, dy, m, strict=True)])
        assert np.array_equal(got, d >= m)
    assert _clears(0.0, 0.75, 0.75) and not _clears(0.0, np.nextafter(0.75, 0.0), 0.75)


# Obstacles of the previous pure-numpy sampler for these specs and seeds: placed
# count, per-region counts and a digest of coordinates and types.
PINNED = [
    (
        ObstacleSpec(fraction=1.0, placement="nonuniform"),
        7,
        175,
        [[8, 7, 8, 7, 6], [8, 8, 6, 8, 8], [8, 8, 7, 7, 5], [8, 8, 6, 6, 5], [6, 4, 8, 8, 7]],
        "73267ed9bd4901ca",
    ),
    (
        ObstacleSpec(fraction=1.0, placement="nonuniform", types=TYPES),
        3,
        180,
        [[8, 8, 6, 8, 6], [8, 7, 5, 6, 8], [7, 8, 8, 8, 8], [8, 8, 7, 6, 7], [8, 8, 8, 4, 7]],
        "ac5f664ed193b613",
    ),
    (
        ObstacleSpec(fraction=1.0, rho=1.5),
        2,
        110,
        [[4, 5, 5, 4, 6], [4, 4, 5, 4, 4], [4, 5, 3, 4, 3], [4, 6, 2, 5, 3], [7, 4, 3, 6, 6]],
        "6dd87ce162670839",
    ),
]


@pytest.mark.parametrize(("spec", "seed", "placed", "per_region", "digest"), PINNED)
def test_maze_worlds_keep_their_obstacles_and_rules(spec, seed, placed, per_region, digest):
    w = build_world(WorldSpec(), spec, seed=seed)
    xy = np.array([[o.x, o.y] for o in w.obstacles])
    raw = xy.tobytes() + ",".join(o.type for o in w.obstacles).encode()
    assert (w.placed, w.meta["placed_per_region"]) == (placed, per_region)
    assert hashlib.sha256(raw).hexdigest()[:16] == digest
    # The rules themselves: spacing min(rho_a, rho_b), start/goal kept clear.
    reg = region_index(xy[:, 0], xy[:, 1], w.region_area, w.rho_regions.shape)
    assert (reg >= 0).all()
    assert np.array_equal(np.bincount(reg, minlength=25).reshape(5, 5), np.array(per_region))
    rho = w.rho_regions.ravel()[reg]
    d = np.hypot(xy[:, None, 0] - xy[None, :, 0], xy[:, None, 1] - xy[None, :, 1])
    np.fill_diagonal(d, np.inf)
    assert (d >= np.minimum(rho[:, None], rho[None, :])).all()
    rad = np.array([o.radius for o in w.obstacles])
    for p in (w.start[:2], w.goal):
        assert (np.hypot(xy[:, 0] - p[0], xy[:, 1] - p[1]) >= spec.clearance + rad).all()
