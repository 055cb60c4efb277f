"""A true z-buffer over planar faces: 1 / z is affine in the pixel (u, v) on a plane, so each face's pixels get their
inverse depth from its plane coefficients and are kept where nearer than what the buffer holds.

Large (and near-plane clipped) faces are filled one by one over their bounding rectangles, masked by their polygon
drawn with OpenCV. Small faces, the many far ones, go through one vectorised pass: each pixel row of each face gives
a span of pixel centres inside its quad (from its edge equations), and only those pixels are generated and tested.
Buffers written in place: `inverse_depth` (H, W) float32, 1 / z along the optical axis (0 = nothing: sky),
`rgb` (H, W, 3) uint8 and `instance` (H, W) uint16.
"""
from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from simradar.camera import fast
from simradar.camera.faces import BODY, MAX_DETAILS, VisibleFaces
from simradar.camera.pinhole import clip_polygon_near, plane_inverse_depth

SHIFT_BITS = 2  # sub-pixel bits of the polygon vertices handed to OpenCV
_SCALE = float(1 << SHIFT_BITS)
MAX_VERTICES = 6  # a quad clipped by one plane has at most 5; polygons are padded by repeating their last vertex
MIN_AREA_PX2 = 0.25  # faces that project smaller than this cover no pixel centre reliably and are skipped
SMALL_AREA_PX2 = 800  # faces that cover at most this are rasterised together in one vectorised pass
_NO_CODES = np.zeros((0, 0), np.uint8)  # fast.face_merge's code map of a face without details: BODY everywhere


@dataclass(frozen=True)
class FacePolygons:
    """R faces ready to fill: rectangles, plane coefficients and projected polygons (absolute pixels).

    G of them (`detailed`) carry detail polygons (windows, wheels, lights)."""

    face: np.ndarray  # (R,) index into the VisibleFaces
    rect_px: np.ndarray  # (R, 4) x0, y0, x1, y1 (exclusive ends), inside the image
    inverse_depth_coef: np.ndarray  # (R, 3) a, b, c with 1 / z = a u + b v + c
    body_uv: np.ndarray  # (R, MAX_VERTICES, 2) float pixels, convex, padded by repeating the last vertex
    clipped: np.ndarray  # (R,) bool: the face crossed the near plane (its polygons may have 5 vertices)
    area_px2: np.ndarray  # (R,) area of the projected polygon
    detailed: np.ndarray  # (G,) indices into the R faces that carry details
    details_uv: np.ndarray  # (G, MAX_DETAILS, MAX_VERTICES, 2) detail polygons on those faces, same convention
    detail_code: np.ndarray  # (G, MAX_DETAILS) colour code of each detail polygon, 0 = none

    def __len__(self) -> int:
        return len(self.face)


def project_polygon(points_camera_m: np.ndarray, intrinsic: np.ndarray) -> np.ndarray:
    """(..., 3) camera-frame points with z > 0 -> (..., 2) pixels (u, v) (written out: batched matmul is slow)."""
    x, y, z = points_camera_m[..., 0], points_camera_m[..., 1], points_camera_m[..., 2]
    u = (intrinsic[0, 0] * x + intrinsic[0, 1] * y) / z + intrinsic[0, 2]
    v = intrinsic[1, 1] * y / z + intrinsic[1, 2]
    return np.stack([u, v], axis=-1)


def _padded(polygon_uv: np.ndarray) -> np.ndarray:
    return np.concatenate([polygon_uv, np.repeat(polygon_uv[-1:], MAX_VERTICES - len(polygon_uv), axis=0)])


def _clipped_details(details_camera_m: np.ndarray, codes: np.ndarray, intrinsic: np.ndarray, near_m: float):
    """Detail quads (MAX_DETAILS, 4, 3) of one face clipped to z >= near_m: (MAX_DETAILS, MAX_VERTICES, 2), codes."""
    details = np.zeros((MAX_DETAILS, MAX_VERTICES, 2))
    out = np.zeros(MAX_DETAILS, int)
    for j in np.flatnonzero(codes):
        sub = clip_polygon_near(details_camera_m[j], near_m)
        if len(sub) >= 3:
            details[j], out[j] = _padded(project_polygon(sub, intrinsic)), codes[j]
    return details, out


def face_polygons(faces: VisibleFaces, intrinsic: np.ndarray, size_px: tuple[int, int], near_m: float) -> FacePolygons:
    """Clip faces to the near plane, project them, and keep those that cover part of the image."""
    n = len(faces)
    body = np.zeros((n, MAX_VERTICES, 2))
    valid = np.ones(n, bool)
    in_front = np.min(faces.corners_camera_m[:, :, 2].T, axis=0) >= near_m
    # The usual case, vectorised: nothing to clip. Quads are padded by repeating their last corner.
    pad = [0, 1, 2, 3] + [3] * (MAX_VERTICES - 4)
    front = np.flatnonzero(in_front)
    body[front] = project_polygon(faces.corners_camera_m[front][:, pad], intrinsic)
    for i in np.flatnonzero(~in_front):  # faces crossing the near plane (boxes beside or behind the camera)
        clipped = clip_polygon_near(faces.corners_camera_m[i], near_m)
        valid[i] = len(clipped) >= 3
        if valid[i]:
            body[i] = _padded(project_polygon(clipped, intrinsic))
    vertices = np.ascontiguousarray(body.transpose(1, 2, 0))  # (MAX_VERTICES, 2, F): numpy reduces short rows slowly
    x, y = vertices[:, 0], vertices[:, 1]
    area = 0.5 * np.abs(np.sum(x * np.roll(y, -1, axis=0) - np.roll(x, -1, axis=0) * y, axis=0))
    lo = np.maximum(np.floor(vertices.min(axis=0)), 0).astype(int).T
    hi = np.minimum(np.ceil(vertices.max(axis=0)).astype(int).T + 1, np.array(size_px))
    keep = np.flatnonzero(valid & (area >= MIN_AREA_PX2) & np.all(hi > lo, axis=1))

    # Details of the kept faces that have them.
    row_of_face = np.full(n, -1)
    row_of_face[keep] = np.arange(len(keep))
    rows = row_of_face[faces.detailed]
    kept = np.flatnonzero(rows >= 0)
    source, detailed = faces.detailed[kept], rows[kept]
    details = np.zeros((len(kept), MAX_DETAILS, MAX_VERTICES, 2))
    codes = faces.detail_code[kept].copy()
    whole = in_front[source]
    details[whole] = project_polygon(faces.details_camera_m[kept[whole]][:, :, pad], intrinsic)
    for g in np.flatnonzero(~whole):
        details[g], codes[g] = _clipped_details(faces.details_camera_m[kept[g]], codes[g], intrinsic, near_m)
    return FacePolygons(
        face=keep,
        rect_px=np.concatenate([lo[keep], hi[keep]], axis=1),
        inverse_depth_coef=plane_inverse_depth(faces.normal_camera[keep], faces.offset_camera_m[keep], intrinsic),
        body_uv=body[keep],
        clipped=~in_front[keep],
        area_px2=area[keep],
        detailed=detailed,
        details_uv=details,
        detail_code=codes,
    )


def rasterise(
    polygons: FacePolygons,
    colour_rgb: np.ndarray,
    instance_value: np.ndarray,
    inverse_depth: np.ndarray,
    rgb: np.ndarray,
    instance: np.ndarray,
    u_px: np.ndarray,
    v_px: np.ndarray,
    use_numba: bool = True,
) -> None:
    """Depth-test every face into `inverse_depth`, `rgb` and `instance` in place (nearer = larger 1 / z wins).

    `colour_rgb` (R, N_CODES, 3) uint8 colour of each code on each face, `instance_value` (R,) its instance id;
    `u_px` (W,), `v_px` (H,) float32 pixel coordinates. The buffers must be C-contiguous. Small faces go through
    one vectorised pass, the others are filled one by one; both test against the same buffer, so the order is
    immaterial. When numba is installed and `use_numba`, the one-by-one fill merges each face compiled
    (`fast.face_merge`) and the small faces are filled face after face compiled (`fast.small_merge`); else with
    OpenCV and numpy (the reference): the same pixels and values.
    """
    if not all(b.flags.c_contiguous for b in (inverse_depth, rgb, instance)):
        raise ValueError("rasterise needs C-contiguous inverse_depth, rgb and instance buffers")
    small = ~polygons.clipped & (polygons.area_px2 <= SMALL_AREA_PX2)  # thin far slivers too, whatever their rectangle
    detail_row = np.full(len(polygons), -1)
    detail_row[polygons.detailed] = np.arange(len(polygons.detailed))
    compiled = use_numba and fast.AVAILABLE
    fill = _fill_each_compiled if compiled else _fill_each
    fill(polygons, np.flatnonzero(~small), detail_row, colour_rgb, instance_value, inverse_depth, rgb, instance,
         u_px, v_px)
    fill_small = _fill_small_compiled if compiled else _fill_small
    fill_small(polygons, np.flatnonzero(small), detail_row, colour_rgb, instance_value, inverse_depth, rgb, instance)


def _face_inputs(polygons, idx, detail_row):
    """Per face of `idx`: fixed-point body and detail polygons relative to its rectangle, detail codes, rows."""
    origin = polygons.rect_px[idx, None, :2].astype(float)
    bodies = np.round((polygons.body_uv[idx] - origin) * _SCALE).astype(np.int32)
    rows = detail_row[idx]  # -1 (no details) picks the zero row appended below
    details_uv = np.concatenate([polygons.details_uv, np.zeros((1, MAX_DETAILS, MAX_VERTICES, 2))])
    details = np.round((details_uv[rows] - origin[:, None]) * _SCALE).astype(np.int32)
    codes = np.concatenate([polygons.detail_code, np.zeros((1, MAX_DETAILS), int)])[rows]
    return bodies, details, codes, rows


def _fill_each_compiled(polygons, idx, detail_row, colour_rgb, instance_value, inverse_depth, rgb, instance, u_px,
                        v_px):
    """`_fill_each` with the polygons drawn by OpenCV as a mask and a colour-code map, merged by `fast.face_merge`."""
    bodies, details, codes, rows = _face_inputs(polygons, idx, detail_row)
    coefs = polygons.inverse_depth_coef[idx].astype(np.float32)
    values = instance_value[idx].tolist()
    taken = np.empty(inverse_depth.shape[1], bool)
    for k, (x0, y0, x1, y1) in enumerate(polygons.rect_px[idx].tolist()):
        shape = (y1 - y0, x1 - x0)
        mask = np.zeros(shape, np.uint8)
        cv2.fillConvexPoly(mask, bodies[k], 255, cv2.LINE_8, SHIFT_BITS)
        code_map = _NO_CODES  # BODY everywhere
        if rows[k] >= 0 and codes[k].any():
            code_map = np.full(shape, BODY, np.uint8)
            for code, poly in zip(codes[k].tolist(), details[k]):
                if code:
                    cv2.fillConvexPoly(code_map, poly, code, cv2.LINE_8, SHIFT_BITS)
        a, b, c = coefs[k]
        fast.face_merge(a, b, c, u_px, v_px, x0, y0, mask, code_map, colour_rgb[idx[k]], values[k], inverse_depth,
                        rgb, instance, taken)


def _fill_each(polygons, idx, detail_row, colour_rgb, instance_value, inverse_depth, rgb, instance, u_px, v_px):
    """One face at a time over its rectangle, masked by its polygon drawn with OpenCV."""
    bodies, details, codes, rows = _face_inputs(polygons, idx, detail_row)
    coefs = polygons.inverse_depth_coef[idx].astype(np.float32)
    colours = colour_rgb[idx].tolist()
    values = instance_value[idx].tolist()
    for k, (x0, y0, x1, y1) in enumerate(polygons.rect_px[idx].tolist()):
        a, b, c = coefs[k]
        inv = (v_px[y0:y1] * b + c)[:, None] + u_px[x0:x1] * a
        shape = inv.shape
        mask = np.zeros(shape, np.uint8)
        cv2.fillConvexPoly(mask, bodies[k], 255, cv2.LINE_8, SHIFT_BITS)
        zb = inverse_depth[y0:y1, x0:x1]
        nearer = cv2.compare(inv, zb, cv2.CMP_GT)
        cv2.bitwise_and(nearer, mask, dst=nearer)
        cv2.copyTo(inv, nearer, zb)
        face_colours = colours[k]
        paint = np.empty((*shape, 3), np.uint8)
        cv2.rectangle(paint, (0, 0), (shape[1], shape[0]), face_colours[BODY], -1)  # far faster than numpy fill
        if rows[k] >= 0:
            for code, poly in zip(codes[k].tolist(), details[k]):
                if code:
                    cv2.fillConvexPoly(paint, poly, face_colours[code], cv2.LINE_8, SHIFT_BITS)
        cv2.copyTo(paint, nearer, rgb[y0:y1, x0:x1])
        cv2.copyTo(np.full(shape, values[k], np.uint16), nearer, instance[y0:y1, x0:x1])


def _edge_functions(quads_uv: np.ndarray) -> np.ndarray:
    """(S, 4, 3) coefficients (A, B, C) of the 4 edges of convex quads (S, 4, 2): A u + B v + C >= 0 inside."""
    x, y = quads_uv[..., 0], quads_uv[..., 1]
    ex, ey = np.roll(x, -1, axis=1) - x, np.roll(y, -1, axis=1) - y
    orientation = np.where(np.sum(x * np.roll(y, -1, axis=1) - np.roll(x, -1, axis=1) * y, axis=1) >= 0, 1.0, -1.0)
    coef = np.stack([-ey, ex, x * ey - y * ex], axis=-1)  # inside a counter-clockwise (in u, v) quad: >= 0
    return coef * orientation[:, None, None]


def _inside(px: np.ndarray, py: np.ndarray, edges: np.ndarray) -> np.ndarray:
    """(P,) bool: pixel centres (px, py) inside (edges included) the quads with edge functions (P, 4, 3)."""
    inside = np.ones(len(px), bool)
    for k in range(4):
        inside &= edges[:, k, 0] * px + edges[:, k, 1] * py + edges[:, k, 2] >= 0
    return inside


def _row_spans(quads_uv: np.ndarray, rect_px: np.ndarray):
    """Pixel centres inside convex quads (S, 4, 2), row by row within their rectangles (S, 4).

    Returns per non-empty span: (K,) quad index, (K,) row y, (K,) first column, (K,) pixel count. A pixel centre
    (x, y) is inside when A x + B y + C >= 0 for every edge: an edge with A = 0 bounds the rows (y >= or <= -C / B),
    the others bound x in each row, from below (A > 0) or above (A < 0), at x = -(B y + C) / A."""
    edges = _edge_functions(quads_uv)  # (S, 4, 3)
    a, b, c = edges[..., 0], edges[..., 1], edges[..., 2]
    level = a == 0
    with np.errstate(divide="ignore", invalid="ignore"):
        slope, intercept, row_bound = -b / a, -c / a, -c / b
    low_slope, low_intercept = np.where(a > 0, slope, 0.0), np.where(a > 0, intercept, -np.inf)
    high_slope, high_intercept = np.where(a < 0, slope, 0.0), np.where(a < 0, intercept, np.inf)
    first_row = np.maximum(np.ceil(np.max(np.where(level & (b > 0), row_bound, -np.inf), axis=1)), rect_px[:, 1])
    end_row = np.minimum(np.floor(np.min(np.where(level & (b < 0), row_bound, np.inf), axis=1)) + 1, rect_px[:, 3])
    height = np.maximum(end_row - first_row, 0).astype(int)
    quad = np.repeat(np.arange(len(rect_px)), height)
    y = (np.arange(len(quad)) - np.repeat(np.cumsum(height) - height, height) + first_row[quad]).astype(int)
    first, last = rect_px[quad, 0].astype(float), rect_px[quad, 2] - 1.0
    for k in range(4):  # column by column: numpy reduces short rows slowly
        first = np.maximum(first, y * np.take(low_slope[:, k], quad) + np.take(low_intercept[:, k], quad))
        last = np.minimum(last, y * np.take(high_slope[:, k], quad) + np.take(high_intercept[:, k], quad))
    first, last = np.ceil(first), np.floor(last)
    ok = last >= first
    first = first[ok].astype(int)
    return quad[ok], y[ok], first, last[ok].astype(int) - first + 1


def _fill_small_compiled(polygons, idx, detail_row, colour_rgb, instance_value, inverse_depth, rgb, instance):
    """`_fill_small` face after face, compiled (`fast.small_merge`): the same pixels and values."""
    if not len(idx):
        return
    fast.small_merge(np.ascontiguousarray(polygons.body_uv[idx, :4]), polygons.rect_px[idx],
                     polygons.inverse_depth_coef[idx], detail_row[idx], polygons.details_uv, polygons.detail_code,
                     colour_rgb[idx], instance_value[idx], inverse_depth, rgb, instance)


def _fill_small(polygons, idx, detail_row, colour_rgb, instance_value, inverse_depth, rgb, instance) -> None:
    """All small, unclipped faces at once: the pixels inside their quads, depth-tested against the buffer."""
    if not len(idx):
        return
    quad, y, x0, count = _row_spans(polygons.body_uv[idx, :4], polygons.rect_px[idx])
    span = np.repeat(np.arange(len(quad)), count)
    local = np.arange(len(span)) - np.repeat(np.cumsum(count) - count, count)  # column offset within the span
    width = inverse_depth.shape[1]
    flat = np.repeat(y * width + x0, count) + local
    coef = polygons.inverse_depth_coef[idx[quad]]  # (K, 3)
    inv_start = coef[:, 0] * x0 + coef[:, 1] * y + coef[:, 2]
    inv = (inv_start[span] + coef[span, 0] * local).astype(np.float32)
    depth_buffer = inverse_depth.reshape(-1)
    keep = np.flatnonzero(inv > depth_buffer[flat])
    if not len(keep):
        return
    face, flat, inv = quad[span[keep]], flat[keep], inv[keep]
    # Several small faces may share a pixel: keep the nearest (largest 1 / z) of each, the first face on ties.
    # 1 / z > 0 here, so its float32 bit pattern orders like its value: one int64 key sorts by (pixel, -1 / z).
    key = (flat.astype(np.int64) << 32) | (0xFFFFFFFF - inv.view(np.uint32).astype(np.int64))
    order = np.argsort(key, kind="stable")
    flat_sorted = flat[order]
    first = order[np.concatenate([[True], flat_sorted[1:] != flat_sorted[:-1]])]
    face, flat, inv = face[first], flat[first], inv[first]
    code = np.full(len(face), BODY)
    rows = detail_row[idx[face]]
    detailed = np.flatnonzero(rows >= 0)  # pixels of vehicle faces
    if len(detailed):
        px, py = (flat[detailed] % width).astype(float), (flat[detailed] // width).astype(float)
        codes = polygons.detail_code[rows[detailed]]  # (P, MAX_DETAILS)
        for j in np.flatnonzero(codes.any(axis=0)):  # details in drawing order: later ones win
            on = np.flatnonzero(codes[:, j] > 0)
            if len(on):
                edges = _edge_functions(polygons.details_uv[:, j, :4])[rows[detailed[on]]]
                hit = on[_inside(px[on], py[on], edges)]
                code[detailed[hit]] = codes[hit, j]
    depth_buffer[flat] = inv
    rgb.reshape(-1, 3)[flat] = colour_rgb[idx[face], code]
    instance.reshape(-1)[flat] = instance_value[idx[face]]
