"""Compiled (numba) full-frame passes of `simradar.camera.render`, each one pass over the pixels with no temporaries:

  `ground_pass`  background, road and marking colours picked by their masks, plus the world-anchored ground grain
                 (what render.py's numpy path does with a copy, two masked copies and texture.add_ground_grain);
  `face_merge`   one large face's depth test and writes (raster._fill_each's compare, masks and three copies);
  `small_merge`  all small faces, face after face over their rows' pixel spans (raster._fill_small's vectorised
                 pass and its sort for the nearest per pixel);
  `finish_pass`  depth = 1 / inverse depth (0 where nothing) and RGB = exposure * RGB + sensor noise, saturated
                 (cv2.divide + cv2.threshold + cv2.addWeighted in the numpy path).

Optional: without numba, `AVAILABLE` is False and render.py runs its numpy/OpenCV path, the reference. Same inputs,
same formulas in float32 with round-half-to-even like OpenCV's saturate_cast: the ground pass and the depth are
bit-exact, and so are the z-buffer merges (depth, instance and colours); the exposure pass agrees to 1 DN (OpenCV
may fuse the multiply-add), which the tests check.
"""
from __future__ import annotations

import numpy as np

try:
    import numba
except ImportError:  # pragma: no cover - depends on the environment
    numba = None

AVAILABLE = numba is not None
_FLOAT32_MAX = float(np.finfo(np.float32).max)


def _ground_pass(out, background, asphalt, marking, road, markings, row0, levels, grain_row0, weight, bias_less_128):
    """out (H, W * 3) uint8 = background; from row `row0` asphalt where `road`, paint where `markings` (band masks
    (H - row0, W), rows from row0); from row `grain_row0` (>= row0) plus the grain: sat(colour + sat(round(levels *
    weight - bias_less_128)) - 128) (levels (rows, W) uint8, weight and bias (rows, W) float32; 0 rows: no grain).
    All images are (rows, W * 3) views. Rows are sliced first and flat loops kept apart from the masked ones, so
    that the compiler vectorises them."""
    height = out.shape[0]
    width = road.shape[1]
    grain_rows = levels.shape[0]
    zero, top, half = np.float32(0.0), np.float32(255.0), np.float32(128.0)
    s3 = np.empty(3 * width, np.float32)  # the grain of one row, per channel
    for y in range(height):
        o, b = out[y], background[y]
        for i in range(3 * width):
            o[i] = b[i]
        if y < row0:
            continue
        a, m, rm, mm = asphalt[y], marking[y], road[y - row0], markings[y - row0]
        for x in range(width):
            if mm[x]:
                for c in range(3):
                    o[3 * x + c] = m[3 * x + c]
            elif rm[x]:
                for c in range(3):
                    o[3 * x + c] = a[3 * x + c]
        g = y - grain_row0
        if 0 <= g < grain_rows:
            lv, wt, bs = levels[g], weight[g], bias_less_128[g]
            for x in range(width):
                s = min(max(np.rint(np.float32(lv[x]) * wt[x] - bs[x]), zero), top) - half
                for c in range(3):
                    s3[3 * x + c] = s
            for i in range(3 * width):
                o[i] = np.uint8(np.int32(min(max(np.float32(o[i]) + s3[i], zero), top)))


def _finish_pass(rgb, inverse_depth, depth, gain, noise, dy, dx, bias):
    """In place: depth (H, W) float32 = 1 / inverse_depth (0 where that is 0 or the reciprocal overflows); rgb =
    sat(round(gain * rgb + noise[dy + y, dx + x] + bias)), rgb (H, W * 3) and noise (rows, cols * 3) uint8 views
    (noise with 0 rows: none, sat(round(gain * rgb)) like cv2.convertScaleAbs)."""
    height, width = inverse_depth.shape
    zero, top, one = np.float32(0.0), np.float32(255.0), np.float32(1.0)
    has_noise = noise.shape[0] > 0
    for y in range(height):
        iv, dp = inverse_depth[y], depth[y]
        for x in range(width):
            d = one / iv[x]  # 1 / 0 = inf (error_model numpy), like OpenCV's divide
            dp[x] = d if d <= _FLOAT32_MAX else zero
        r = rgb[y]
        if has_noise:
            n = noise[dy + y, 3 * dx :]
            for i in range(3 * width):
                v = np.rint(np.float32(r[i]) * gain + (np.float32(n[i]) + bias))
                r[i] = np.uint8(np.int32(min(max(v, zero), top)))
        else:
            for i in range(3 * width):
                r[i] = np.uint8(np.int32(min(max(np.rint(np.float32(r[i]) * gain), zero), top)))


def face_merge(a, b, c, u_px, v_px, x0, y0, mask, codes, colours, value, inverse_depth, rgb, instance, taken):
    """Depth-test one face over its rectangle (x0, y0) + mask.shape into the buffers, in place: 1 / z = (v b + c) +
    u a in float32 (as raster._fill_each); where `mask` and nearer than `inverse_depth`, write 1 / z, the colour
    `colours[codes]` ((N_CODES, 3) uint8 indexed by the (h, w) uint8 code map; a code map with no rows: BODY
    everywhere) and the instance `value`. `taken` is a (>= w,) bool scratch row. Per row, the depth test and the
    depth and instance writes are one branch-free loop (the compiler vectorises it), the colours a second one."""
    height, width = mask.shape
    plain = codes.shape[0] == 0
    for j in range(height):
        row = v_px[y0 + j] * b + c
        zb, px, ids, m = inverse_depth[y0 + j, x0:], rgb[y0 + j, x0:], instance[y0 + j, x0:], mask[j]
        for i in range(width):
            inv = row + u_px[x0 + i] * a
            old = zb[i]
            take = (m[i] != 0) & (inv > old)
            zb[i] = inv if take else old
            ids[i] = value if take else ids[i]
            taken[i] = take
        if plain:
            for i in range(width):
                if taken[i]:
                    for ch in range(3):
                        px[i, ch] = colours[1, ch]  # faces.BODY
        else:
            cd = codes[j]
            for i in range(width):
                if taken[i]:
                    for ch in range(3):
                        px[i, ch] = colours[cd[i], ch]


def _edges(quad, out):
    """out (4, 3) = raster._edge_functions of one convex quad (4, 2) float64, the same operations in the same
    order: edge k's (A, B, C) = (-ey, ex, x ey - y ex), times the sign of the orientation sum."""
    total = 0.0
    for k in range(4):
        k1 = (k + 1) % 4
        total += quad[k, 0] * quad[k1, 1] - quad[k1, 0] * quad[k, 1]
    sense = 1.0 if total >= 0 else -1.0
    for k in range(4):
        k1 = (k + 1) % 4
        x, y = quad[k, 0], quad[k, 1]
        ex, ey = quad[k1, 0] - x, quad[k1, 1] - y
        out[k, 0] = -ey * sense
        out[k, 1] = ex * sense
        out[k, 2] = (x * ey - y * ex) * sense


def small_merge(quads, rects, coefs, detail_rows, details_uv, detail_code, colours, values, inverse_depth, rgb,
                instance):
    """raster._fill_small, face after face: the pixel centres inside each convex quad (S, 4, 2), row by row in its
    rectangle (S, 4) (raster._row_spans' bounds, the same float64 operations), 1 / z = float32((a x0 + b y + c) + a
    (x - x0)) with x0 the span's first column (coefs (S, 3)), written with the colour `colours[s, code]` ((S, N_CODES,
    3) uint8) and `values[s]` where strictly nearer than the buffer. Strictly nearer, in face order: per pixel the
    nearest face wins and the first of equals, as the reference's sort. `code` is BODY unless the pixel centre is
    inside a detail quad (details_uv (G, MAX_DETAILS, >= 4, 2), detail_code (G, MAX_DETAILS), row detail_rows[s],
    -1 for none), the last such detail winning."""
    edges = np.empty((4, 3))
    detail_edges = np.empty((4, 3))
    n_details = detail_code.shape[1]
    for s in range(quads.shape[0]):
        _edges(quads[s], edges)
        row_lo, row_hi = -np.inf, np.inf
        for k in range(4):
            a, b = edges[k, 0], edges[k, 1]
            if a == 0:
                if b > 0:
                    row_lo = max(row_lo, -edges[k, 2] / b)
                elif b < 0:
                    row_hi = min(row_hi, -edges[k, 2] / b)
        first_row = max(np.ceil(row_lo), np.float64(rects[s, 1]))
        end_row = min(np.floor(row_hi) + 1, np.float64(rects[s, 3]))
        ca, cb, cc = coefs[s, 0], coefs[s, 1], coefs[s, 2]
        row = detail_rows[s]
        for yi in range(int(first_row), int(first_row) + max(int(end_row - first_row), 0)):
            y = np.float64(yi)
            first, last = np.float64(rects[s, 0]), rects[s, 2] - 1.0
            for k in range(4):
                a = edges[k, 0]
                if a > 0:
                    first = max(first, y * (-edges[k, 1] / a) + (-edges[k, 2] / a))
                elif a < 0:
                    last = min(last, y * (-edges[k, 1] / a) + (-edges[k, 2] / a))
            first, last = np.ceil(first), np.floor(last)
            if not last >= first:
                continue
            x0 = int(first)
            start = ca * np.float64(x0) + cb * y + cc
            zb, px, ids = inverse_depth[yi], rgb[yi], instance[yi]
            for xi in range(x0, int(last) + 1):
                inv = np.float32(start + ca * np.float64(xi - x0))
                if not inv > zb[xi]:
                    continue
                code = 1  # faces.BODY
                if row >= 0:
                    fx = np.float64(xi)
                    for j in range(n_details):
                        dc = detail_code[row, j]
                        if dc > 0:
                            _edges(details_uv[row, j], detail_edges)
                            inside = True
                            for k in range(4):
                                if not (detail_edges[k, 0] * fx + detail_edges[k, 1] * y + detail_edges[k, 2] >= 0):
                                    inside = False
                            if inside:
                                code = dc
                zb[xi] = inv
                for ch in range(3):
                    px[xi, ch] = colours[s, code, ch]
                ids[xi] = values[s]


if AVAILABLE:
    _edges = numba.njit(cache=True, nogil=True, inline="always")(_edges)
    small_merge = numba.njit(cache=True, nogil=True, error_model="numpy")(small_merge)
    face_merge = numba.njit(cache=True, nogil=True)(face_merge)
    _ground_pass = numba.njit(cache=True, nogil=True, error_model="numpy")(_ground_pass)
    _finish_pass = numba.njit(cache=True, nogil=True, error_model="numpy")(_finish_pass)

_NO_NOISE = np.zeros((0, 3), np.uint8)
_NO_GRAIN_U8 = np.zeros((0, 1), np.uint8)
_NO_GRAIN_F32 = np.zeros((0, 1), np.float32)


def _rows(image: np.ndarray) -> np.ndarray:
    """(H, W, 3) -> (H, W * 3) view."""
    return image.reshape(image.shape[0], -1)


def ground_pass(out: np.ndarray, background: np.ndarray, asphalt: np.ndarray, marking: np.ndarray, road: np.ndarray,
                markings: np.ndarray, row0: int, grain) -> None:
    """See `_ground_pass`: images (H, W, 3) uint8, masks (H - row0, W); `grain` is (levels, GroundGrain) or None."""
    levels, grain_row0, weight, bias = (_NO_GRAIN_U8, out.shape[0], _NO_GRAIN_F32, _NO_GRAIN_F32) if grain is None \
        else (grain[0], grain[1].row0, grain[1].weight, grain[1].bias_less_128)
    _ground_pass(_rows(out), _rows(background), _rows(asphalt), _rows(marking), road, markings, int(row0), levels,
                 int(grain_row0), weight, bias)


def finish_pass(rgb: np.ndarray, inverse_depth: np.ndarray, depth: np.ndarray, exposure: float,
                noise: np.ndarray | None, dy: int, dx: int, offset: int) -> None:
    """See `_finish_pass`: rgb (H, W, 3), `noise` the (rows, cols, 3) tile read from (dy, dx) on, less `offset`;
    None: no sensor noise."""
    _finish_pass(_rows(rgb), inverse_depth, depth, np.float32(exposure), _NO_NOISE if noise is None else _rows(noise),
                 int(dy), int(dx), np.float32(-offset))
