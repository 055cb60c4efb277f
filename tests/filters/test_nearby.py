"""`star_vlm.filters.nearby`: the grid-cell restriction of the lidar filters' k-d trees against brute force."""
import numpy as np
import pytest

from star_vlm.filters.nearby import ball_pairs, rows_near


def _brute_pairs(points, queries, radius, p):
    radius = np.broadcast_to(radius, (len(queries),))
    diff = np.abs(queries[:, None, :] - points[None, :, :])
    dist = diff.max(axis=2) if p == np.inf else np.sqrt((diff ** 2).sum(axis=2))
    q, i = np.nonzero(dist <= radius[:, None])
    return q, i


@pytest.mark.parametrize("p", [2.0, np.inf])
def test_ball_pairs_equal_brute_force_on_a_grid_and_at_random(p):
    rng = np.random.default_rng(3)
    # points on exact multiples of the reach (cell edges) and at random, two clusters far apart
    grid = np.stack(np.meshgrid(np.arange(-6, 7) * 1.5, np.arange(-4, 5) * 1.5), axis=-1).reshape(-1, 2)
    points = np.concatenate([grid, rng.uniform(-10, 10, (3000, 2)), rng.uniform(-10, 10, (500, 2)) + [1e5, 0]])
    queries = np.concatenate([grid[::7] + 1e-12, rng.uniform(-10, 10, (200, 2)), [[1e5, 0.0]]])
    for radius in (1.5, rng.uniform(0.1, 1.5, len(queries))):
        q, i = ball_pairs(points, queries, radius, p=p)
        q_ref, i_ref = _brute_pairs(points, queries, radius, p)
        np.testing.assert_array_equal(q, q_ref)  # by query row, point rows ascending, as brute force
        np.testing.assert_array_equal(i, i_ref)


def test_rows_near_keeps_the_reachable_rows_and_drops_most_far_ones():
    rng = np.random.default_rng(5)
    points = rng.uniform(0, 1000, (20000, 2))
    queries = rng.uniform(0, 1000, (50, 2))
    rows = rows_near(points, queries, 8.0)
    _, reachable = _brute_pairs(points, queries, 8.0, np.inf)
    assert set(reachable) <= set(rows) and len(reachable) > 20
    far = np.min(np.abs(points[:, None, :] - queries[None]).max(axis=2), axis=1) > 2 * 8.0 * 1.01  # 2 cells away
    assert np.isin(np.flatnonzero(far), rows).mean() < 0.1  # hash slots shared with a marked cell: about 1/32
    assert rows_near(points[:0], queries, 8.0).size == 0 and rows_near(points, queries[:0], 8.0).size == 0
