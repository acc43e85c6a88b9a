import numpy as np

from navtuner_cli.nav.gaps import find_gaps, inflate

N = 512
ANG = -np.pi + (np.arange(N) + 0.5) * 2 * np.pi / N
R_INF = 0.177


def b(angle):
    return int((angle + np.pi) / (2 * np.pi / N))


def cylinders(obs, radius):
    r = np.full(N, np.inf)
    for cx, cy, rad in obs:
        proj = cx * np.cos(ANG) + cy * np.sin(ANG)
        disc = rad * rad - (cx * cx + cy * cy - proj**2)
        t = proj - np.sqrt(np.maximum(disc, 0.0))
        r = np.where((disc >= 0) & (t > 0), np.minimum(r, t), r)
    return np.minimum(r, radius)


def test_free_circle_has_no_gap():
    assert find_gaps(np.full(N, 3.0), 3.0, R_INF) == []


def test_closed_ring_has_no_gap():
    assert find_gaps(np.full(N, 1.0), 3.0, R_INF) == []


def test_inflation_of_one_point():
    r = np.full(N, 3.0)
    r[256] = 1.0
    inf = inflate(r, 3.0, 0.2)
    assert np.isclose(inf[256], 0.8)
    half = np.arcsin(0.2)  # [rad] occluded half-width
    blocked = np.flatnonzero(inf < 3.0)
    width = 2 * np.pi / N
    assert abs(len(blocked) * width - 2 * half) <= 2 * width
    assert np.all(inf[blocked] <= np.sqrt(1 - 0.04) + 1e-9)


def test_ring_with_one_opening_gives_one_gap_in_the_opening():
    r = np.full(N, 1.0)
    lo, hi = b(np.deg2rad(20)), b(np.deg2rad(60))
    r[lo:hi] = 3.0
    gaps = find_gaps(r, 3.0, R_INF)
    assert len(gaps) == 1
    g = gaps[0]
    assert g.kind == "free"
    assert lo < g.right <= g.left < hi  # inflation narrows the opening
    ang = np.arctan2(g.goal[1], g.goal[0])
    assert np.isclose(ang, np.deg2rad(40), atol=np.deg2rad(1.0))
    assert np.isclose(np.hypot(*g.goal), 3.0 - 0.5 * R_INF)


def test_pocket_behind_a_jump_is_a_gap():
    # a closed room at 1 m with a 40 deg alcove 2.5 m deep, all inside the radius
    r = np.full(N, 1.0)
    lo, hi = b(np.deg2rad(-20)), b(np.deg2rad(20))
    r[lo:hi] = 2.5
    gaps = find_gaps(r, 3.0, R_INF)
    assert len(gaps) == 1
    assert gaps[0].kind == "pocket"
    assert np.isclose(np.arctan2(gaps[0].goal[1], gaps[0].goal[0]), 0.0, atol=0.02)
    assert 2.0 < np.hypot(*gaps[0].goal) < 2.5


def test_pocket_next_to_free_space_merges():
    r = np.full(N, 1.0)
    r[b(np.deg2rad(-20)) : b(np.deg2rad(20))] = 2.5  # pocket
    r[b(np.deg2rad(20)) : b(np.deg2rad(50))] = 3.0  # free, right next to it
    gaps = find_gaps(r, 3.0, R_INF)
    assert len(gaps) == 1 and gaps[0].kind == "merged"
    # the goal lies in the free part
    assert np.arctan2(gaps[0].goal[1], gaps[0].goal[0]) > np.deg2rad(20)


def test_small_jump_is_not_a_side():
    r = np.full(N, 1.0)
    r[b(np.deg2rad(-20)) : b(np.deg2rad(20))] = 1.0 + 1.5 * R_INF  # < 2 x inflation deeper
    assert find_gaps(r, 3.0, R_INF) == []


def test_single_obstacle_ahead_is_passed_on_both_sides():
    r = cylinders([(1.5, 0.0, 0.15)], 3.0)
    gaps = find_gaps(r, 3.0, R_INF)
    blocked = np.flatnonzero(inflate(r, 3.0, R_INF) < 3.0)
    free_bins = N - len(blocked)
    assert len(gaps) == int(np.ceil(free_bins / 128))  # split into <= 90 deg parts
    angles = np.array([np.arctan2(g.goal[1], g.goal[0]) for g in gaps])
    assert np.any((angles > 0) & (angles < 1.2)) and np.any((angles < 0) & (angles > -1.2))
    for g in gaps:  # goals keep the inflation radius from the obstacle
        assert np.hypot(g.goal[0] - 1.5, g.goal[1]) > 0.15 + R_INF


def test_smaller_radius_gives_fewer_nearer_gaps():
    obs = [(1.2, 0.4, 0.15), (2.2, -1.0, 0.15), (2.6, 1.4, 0.15), (3.9, -0.2, 0.15),
           (4.2, 1.2, 0.15), (4.5, -2.0, 0.15)]  # fmt: skip
    counts, dists = [], []
    for radius in (1.5, 3.0, 5.0):
        gaps = find_gaps(cylinders(obs, radius), radius, R_INF)
        counts.append(len(gaps))
        dists.append(max(np.hypot(*g.goal) for g in gaps))
    assert counts[0] < counts[1] < counts[2]
    assert dists[0] < dists[1] < dists[2]
    assert dists[0] <= 1.5
