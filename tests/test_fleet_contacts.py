"""Drone-drone contacts (quadgym/fleet/contacts.py): swept spheres over a substep."""

import numpy as np
import pytest

from quadgym.fleet.contacts import (
    pairwise_distance_m,
    swept_contacts,
    swept_contacts_path,
    vehicle_radius_m,
)
from quadgym.fleet.neighbours import nearest_distance_m
from quadgym.fleet.pairs import pair_differences, pair_indices

R = 0.2


def test_overlapping_drones_collide_naming_the_pair():
    pos = np.array([[[0, 0, -1.0], [3, 0, -1.0], [5, 0, -1.0], [3.3, 0, -1.0]]])
    c = swept_contacts(pos, pos, R)
    assert c.collided.tolist() == [True]
    assert c.pair.tolist() == [[1, 3]]
    assert c.time_fraction[0] == 0.0
    assert c.min_separation_m[0] == pytest.approx(0.3)
    assert np.argwhere(c.colliding[0]).tolist() == [[1, 3]]


def test_drones_crossing_between_samples_are_detected():
    """Head-on at 10 m/s each over a 0.1 s step: 1 m apart before, swapped after."""
    start = np.array([[[-0.5, 0, -1.0], [0.5, 0, -1.0]]])
    end = start[:, ::-1].copy()
    at_ends = pairwise_distance_m(np.concatenate([start, end]))[:, 0, 1]
    assert np.all(at_ends > 2 * R)  # sampling only at the ends misses the crash
    c = swept_contacts(start, end, R)
    assert c.collided[0] and c.pair[0].tolist() == [0, 1]
    assert c.min_separation_m[0] == pytest.approx(0.0, abs=1e-12)
    # Closing speed 2 m per step: they touch when the 1 m gap has shrunk to 2 R.
    assert c.time_fraction[0] == pytest.approx((1.0 - 2 * R) / 2.0)


def test_near_miss_is_no_collision_and_reports_the_closest_approach():
    start = np.array([[[-1.0, 0, -1.0], [1.0, 0.41, -1.0]]])
    end = np.array([[[1.0, 0, -1.0], [-1.0, 0.41, -1.0]]])
    c = swept_contacts(start, end, R)
    assert not c.collided[0]
    assert c.pair[0].tolist() == [-1, -1] and np.isnan(c.time_fraction[0])
    assert c.min_separation_m[0] == pytest.approx(0.41)


def test_first_pair_is_the_one_that_touches_earliest():
    # Pair (0, 1) closes slowly, pair (1, 2) quickly; both touch within the substep.
    start = np.array([[[-0.05, 0, -1.0], [0.5, 0, -1.0], [1.5, 0, -1.0]]])
    end = np.array([[[0.15, 0, -1.0], [0.5, 0, -1.0], [0.6, 0, -1.0]]])
    c = swept_contacts(start, end, R)
    assert c.pair[0].tolist() == [1, 2]
    assert c.time_fraction[0] == pytest.approx((1.0 - 2 * R) / 0.9)  # (0, 1) touches at 0.75
    assert c.colliding[0, 0, 1] and c.colliding[0, 1, 2] and not c.colliding[0, 0, 2]


def test_swept_minimum_matches_dense_sampling():
    rng = np.random.default_rng(3)
    start = rng.uniform(-2, 2, (16, 6, 3))
    end = start + rng.uniform(-1.5, 1.5, (16, 6, 3))
    c = swept_contacts(start, end, R)
    t = np.linspace(0.0, 1.0, 4001)[:, None, None, None]
    path = start + t * (end - start)  # (T, N, K, 3)
    d = np.linalg.norm(path[..., None, :, :] - path[..., :, None, :], axis=-1)
    iu = np.triu_indices(6, 1)
    dense = d[..., iu[0], iu[1]].min(axis=(0, 2))
    assert np.all(c.min_separation_m <= dense + 1e-12)
    np.testing.assert_allclose(c.min_separation_m, dense, atol=2e-3)
    np.testing.assert_array_equal(c.collided, dense < 2 * R)


def test_batched_equals_one_env_at_a_time_and_per_drone_radii():
    rng = np.random.default_rng(4)
    start = rng.uniform(-1, 1, (8, 5, 3))
    end = start + rng.uniform(-0.5, 0.5, (8, 5, 3))
    radius = rng.uniform(0.05, 0.3, (8, 5))
    c = swept_contacts(start, end, radius)
    for n in range(8):
        one = swept_contacts(start[n : n + 1], end[n : n + 1], radius[n : n + 1])
        for field, value in zip(c._fields, c):
            np.testing.assert_array_equal(value[n], getattr(one, field)[0])
    # A pair collides when its closest approach is below the sum of its own two radii.
    i, j = 0, 1
    two = swept_contacts(start[:, [i, j]], end[:, [i, j]], radius[:, [i, j]])
    np.testing.assert_array_equal(two.collided, two.min_separation_m < radius[:, i] + radius[:, j])


def test_one_drone_has_no_pair_and_bad_radius_is_refused():
    pos = np.zeros((3, 1, 3))
    c = swept_contacts(pos, pos, R)
    assert not c.collided.any() and np.all(np.isinf(c.min_separation_m))
    with pytest.raises(ValueError, match="radius_m must be finite and > 0"):
        swept_contacts(np.zeros((1, 2, 3)), np.zeros((1, 2, 3)), 0.0)
    with pytest.raises(ValueError, match=r"shape \(N, K, 3\)"):
        swept_contacts(np.zeros((2, 3)), np.zeros((2, 3)), R)
    assert vehicle_radius_m(0.31, 0.127) == pytest.approx(0.437)


def test_a_path_of_substeps_equals_its_substeps_one_by_one():
    rng = np.random.default_rng(9)
    path = np.cumsum(rng.normal(0, 0.3, (5, 40, 4, 3)), axis=0)  # 4 substeps, 40 envs
    whole = swept_contacts_path(path, R)
    parts = [swept_contacts(path[s], path[s + 1], R) for s in range(4)]
    assert whole.collided.any() and not whole.collided.all()
    for n in range(40):
        hits = [s for s in range(4) if parts[s].collided[n]]
        assert whole.collided[n] == bool(hits)
        seps = [p.min_separation_m[n] for p in parts]
        assert whole.min_separation_m[n] == min(seps)
        if hits:
            s = hits[0]
            assert whole.pair[n].tolist() == parts[s].pair[n].tolist()
            assert whole.time_fraction[n] == (s + parts[s].time_fraction[n]) / 4
            np.testing.assert_array_equal(whole.colliding[n], parts[s].colliding[n])
        else:
            assert whole.pair[n].tolist() == [-1, -1] and np.isnan(whole.time_fraction[n])


def test_pair_differences_equal_the_gathered_differences_and_keep_a_nan_in_its_pairs():
    rng = np.random.default_rng(11)
    values = rng.normal(0, 1e3, (3, 50, 6))
    values[1, 7, 2] = np.nan
    values[2, 9, 0] = np.inf
    ii, jj = pair_indices(6)
    expected = values[..., jj] - values[..., ii]
    got = pair_differences(values)
    np.testing.assert_array_equal(got, expected)  # NaN where expected has NaN, nowhere else
    assert np.isnan(got[1, 7]).sum() == 5 and np.isfinite(got[1, 6]).all()


def test_nearest_distance_is_the_smallest_pairwise_distance_of_each_drone():
    rng = np.random.default_rng(12)
    pos = rng.uniform(-3, 3, (20, 5, 3))
    dist = pairwise_distance_m(pos)
    dist[:, np.arange(5), np.arange(5)] = np.inf
    np.testing.assert_allclose(nearest_distance_m(pos), dist.min(axis=2), rtol=1e-15)
    assert np.isinf(nearest_distance_m(pos[:, :1])).all()
