"""`rows_near`: the rows of a large 2-D point set (projected lidar points of a batch) that can lie within a search
reach of some query point (radar points), found by grid cells, so that the k-d tree of `lidar_neighbours` is built
on those rows only instead of on every lidar point of the batch; `ball_pairs`: the pairs within a radius, found by
the same grid cells in one compiled pass (`ball_pairs_tree`, a k-d tree of the `rows_near` rows, is its reference).

A point within `reach` of a query (Euclidean or maximum norm) lies in the query's grid cell (side >= reach) or in
one of the 8 around it; the rows of those cells are a superset of the rows any search within `reach` returns, so a
tree of them answers such a search with the same points (their row numbers mapped back with the returned index);
a k-nearest search, the same neighbours up to which of exactly equidistant points it names. The cells are marked in
a hash table (Fibonacci hashing of the cell key), so a far cell that shares a slot with a marked one only adds rows.
"""
from __future__ import annotations

import itertools

import numba
import numpy as np
from scipy.spatial import cKDTree

CELL_SPARE = 1.0 + 1e-6  # cell side = reach x this (+ 1e-9): rounding never puts a point within reach two cells away
_AROUND = np.array([(du, dv) for du in (-1, 0, 1) for dv in (-1, 0, 1)], dtype=np.float64)  # a cell and its 8
_HERE = np.zeros((1, 2))  # the cell itself
_ROW = 2.0 ** 24  # cell key = column x this + row (cells whose keys round together only add rows)
_MIX = np.uint64(0x9E3779B97F4A7C15)  # Fibonacci hashing of the cell key into the table of marked cells
FILL = 32  # table slots per marked cell: about 1/32 of the far cells share a slot with a marked one


def _cell_keys(xy: np.ndarray, per_m: float, offset: np.ndarray = _HERE) -> np.ndarray:
    """(N, len(offset)) float64 keys of the grid cells (per_m cells per unit) of xy (N, 2), moved by whole cells
    `offset` (K, 2)."""
    column = np.floor(xy[:, 0] * per_m)[:, None] + offset[:, 0]
    column *= _ROW
    column += np.floor(xy[:, 1] * per_m)[:, None] + offset[:, 1]
    return column


def _slots(keys: np.ndarray, bits: int) -> np.ndarray:
    slot = keys.astype(np.int64).view(np.uint64)
    slot *= _MIX
    slot >>= np.uint64(64 - bits)
    return slot


def rows_near(points: np.ndarray, queries: np.ndarray, reach: float) -> np.ndarray:
    """(R,) sorted rows of `points` (P, 2) in the grid cells of the `queries` (Q, 2) and the cells around them (and
    a few more that share a hash slot with one), for searches within `reach` (same units as the coordinates)."""
    if not len(points) or not len(queries):
        return np.zeros(0, dtype=np.int64)
    per_m = 1.0 / (reach * CELL_SPARE + 1e-9)  # cells per unit: one formula for points and queries alike
    bits = max(16, int(np.ceil(np.log2(len(queries) * len(_AROUND) * FILL))))
    marked = np.zeros(1 << bits, dtype=bool)
    marked[_slots(_cell_keys(queries, per_m, _AROUND), bits)] = True
    return np.flatnonzero(marked[_slots(_cell_keys(points, per_m)[:, 0], bits)])


def ball_pairs(points: np.ndarray, queries: np.ndarray, radius: np.ndarray | float,
               p: float = 2.0) -> tuple[np.ndarray, np.ndarray]:
    """(query row, point row) of every pair within `radius` (per query row or one value) in the Minkowski p-norm
    (2 or inf), by query row, point rows ascending. One compiled pass over the points (`_cell_pairs`): each looks
    up its grid cell (side >= the largest radius) in a hash table of the cells the queries and their 8 neighbours
    occupy, and is tested against those queries exactly as scipy's k-d tree tests a point: 2-norm (dx dx + dy dy)
    <= r r, maximum norm max(|dx|, |dy|) <= r (`ball_pairs_tree`, the k-d tree reference, gives the same pairs)."""
    if p not in (2.0, np.inf):
        raise ValueError(f"ball_pairs: p = {p}; valid: 2, inf")
    radius = np.ascontiguousarray(np.broadcast_to(np.asarray(radius, dtype=np.float64), (len(queries),)))
    if not len(points) or not len(queries):
        return np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64)
    per_m = 1.0 / (float(radius.max()) * CELL_SPARE + 1e-9)  # cells per unit, as `rows_near`
    bits = max(4, int(np.ceil(np.log2(len(queries) * len(_AROUND) * 2))))  # hash table at most half full
    return _cell_pairs(np.ascontiguousarray(points, dtype=np.float64), np.ascontiguousarray(queries, dtype=np.float64),
                       radius, per_m, bits, p == np.inf)


@numba.njit(cache=True)
def _cell_slot(cx: int, cy: int, bits: int) -> int:
    mixed = np.uint64(cx) * np.uint64(0x9E3779B97F4A7C15) + np.uint64(cy) * np.uint64(0xC2B2AE3D27D4EB4F)
    return np.int64(mixed >> np.uint64(64 - bits))


@numba.njit(cache=True)
def _cell_pairs(points: np.ndarray, queries: np.ndarray, radius: np.ndarray, per_m: float, bits: int,
                max_norm: bool) -> tuple[np.ndarray, np.ndarray]:
    """`ball_pairs` of float64 points (P, 2) and queries (Q, 2), radius (Q,); cells are floor(x per_m)."""
    size = 1 << bits
    mask = size - 1
    cell_x, cell_y = np.zeros(size, np.int64), np.zeros(size, np.int64)
    head = np.full(size, -1, np.int64)  # slot -> first entry of its cell's queries; -1: empty slot
    entry_query, entry_next = np.empty(9 * len(queries), np.int64), np.empty(9 * len(queries), np.int64)
    entries = 0
    for q in range(len(queries)):  # each query in its cell and the 8 around it (linear probing)
        qx, qy = np.int64(np.floor(queries[q, 0] * per_m)), np.int64(np.floor(queries[q, 1] * per_m))
        for du in range(-1, 2):
            for dv in range(-1, 2):
                cx, cy = qx + du, qy + dv
                slot = _cell_slot(cx, cy, bits)
                while head[slot] >= 0 and (cell_x[slot] != cx or cell_y[slot] != cy):
                    slot = (slot + 1) & mask
                cell_x[slot], cell_y[slot] = cx, cy
                entry_query[entries], entry_next[entries] = q, head[slot]
                head[slot] = entries
                entries += 1
    count = np.zeros(len(queries) + 1, np.int64)
    query_row, point_row = np.empty(0, np.int64), np.empty(0, np.int64)
    for sweep in range(2):  # count the pairs per query, then place them: by query, point rows ascending
        for i in range(len(points)):
            cx, cy = np.int64(np.floor(points[i, 0] * per_m)), np.int64(np.floor(points[i, 1] * per_m))
            slot = _cell_slot(cx, cy, bits)
            while head[slot] >= 0 and (cell_x[slot] != cx or cell_y[slot] != cy):
                slot = (slot + 1) & mask
            e = head[slot]
            while e >= 0:
                q = entry_query[e]
                dx, dy = points[i, 0] - queries[q, 0], points[i, 1] - queries[q, 1]
                if max_norm:
                    inside = max(abs(dx), abs(dy)) <= radius[q]
                else:
                    inside = dx * dx + dy * dy <= radius[q] * radius[q]
                if inside:
                    if sweep == 0:
                        count[q + 1] += 1
                    else:
                        query_row[count[q]], point_row[count[q]] = q, i
                        count[q] += 1
                e = entry_next[e]
        if sweep == 0:
            count = np.cumsum(count)
            query_row, point_row = np.empty(count[-1], np.int64), np.empty(count[-1], np.int64)
    return query_row, point_row


def ball_pairs_tree(points: np.ndarray, queries: np.ndarray, radius: np.ndarray | float,
                    p: float = 2.0) -> tuple[np.ndarray, np.ndarray]:
    """The k-d tree reference of `ball_pairs` (tests): one k-d tree of the `rows_near` points. The maximum norm is
    searched as the Euclidean ball around it, then tested exactly: max |difference| <= radius, the comparison
    scipy makes."""
    if p not in (2.0, np.inf):
        raise ValueError(f"ball_pairs: p = {p}; valid: 2, inf")
    reach = float(np.max(radius, initial=0.0))
    rows = rows_near(points, queries, reach)
    if not len(rows):
        return np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64)
    tree = cKDTree(points[rows], balanced_tree=False, compact_nodes=False)
    search = radius if p == 2.0 else np.asarray(radius) * (np.sqrt(2.0) * (1.0 + 1e-9))
    hits = tree.query_ball_point(queries, r=search)
    lengths = np.fromiter(map(len, hits), dtype=np.int64, count=len(queries))
    query = np.repeat(np.arange(len(queries)), lengths)
    point = rows[np.fromiter(itertools.chain.from_iterable(hits), dtype=np.int64, count=int(lengths.sum()))]
    if p == np.inf:
        gap = np.maximum(np.abs(points[point, 0] - queries[query, 0]), np.abs(points[point, 1] - queries[query, 1]))
        inside = gap <= np.broadcast_to(radius, (len(queries),))[query]
        query, point = query[inside], point[inside]
    return query, point
