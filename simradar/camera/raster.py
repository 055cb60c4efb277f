"""A true z-buffer over planar faces: 1 / z is affine in the pixel (u, v) on a plane, so each face is filled over
its bounding rectangle from its plane coefficients, masked by its projected polygon, and kept where nearer.

Buffers written in place: `inverse_depth` (H, W) float32, 1 / z along the optical axis (0 = nothing: sky),
`rgb` (H, W, 3) uint8 and `instance` (H, W) uint16.
"""
from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from simradar.camera.faces import BODY, MAX_DETAILS, VisibleFaces
from simradar.camera.pinhole import clip_polygon_near, plane_inverse_depth

SHIFT_BITS = 2  # sub-pixel bits of the polygon vertices handed to OpenCV
_SCALE = float(1 << SHIFT_BITS)
MAX_VERTICES = 6  # a quad clipped by one plane has at most 5; polygons are padded by repeating their last vertex
MIN_AREA_PX2 = 0.25  # faces that project smaller than this cover no pixel centre reliably and are skipped
SMALL_RECT_PX2 = 400  # faces whose rectangle is at most this are rasterised together in one vectorised pass


@dataclass(frozen=True)
class FacePolygons:
    """R faces ready to fill: rectangles, plane coefficients and projected polygons (absolute pixels)."""

    face: np.ndarray  # (R,) index into the VisibleFaces
    rect_px: np.ndarray  # (R, 4) x0, y0, x1, y1 (exclusive ends), inside the image
    inverse_depth_coef: np.ndarray  # (R, 3) a, b, c with 1 / z = a u + b v + c
    body_uv: np.ndarray  # (R, MAX_VERTICES, 2) float pixels, convex, padded by repeating the last vertex
    details_uv: np.ndarray  # (R, MAX_DETAILS, MAX_VERTICES, 2) detail polygons on the face, same convention
    detail_code: np.ndarray  # (R, MAX_DETAILS) colour code of each detail polygon, 0 = none
    clipped: np.ndarray  # (R,) bool: the face crossed the near plane (its polygons may have 5 vertices)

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


def _clipped_uv(
    faces: VisibleFaces, i: int, intrinsic: np.ndarray, near_m: float
) -> tuple[np.ndarray | None, np.ndarray, np.ndarray]:
    """Face i clipped to z >= near_m and projected: body (MAX_VERTICES, 2) or None, details, detail codes."""
    body = clip_polygon_near(faces.corners_camera_m[i], near_m)
    details = np.zeros((MAX_DETAILS, MAX_VERTICES, 2))
    codes = np.zeros(MAX_DETAILS, int)
    if len(body) < 3:
        return None, details, codes
    for j in np.flatnonzero(faces.detail_code[i]):
        sub = clip_polygon_near(faces.details_camera_m[i, j], near_m)
        if len(sub) >= 3:
            details[j], codes[j] = _padded(project_polygon(sub, intrinsic)), faces.detail_code[i, j]
    return _padded(project_polygon(body, intrinsic)), details, codes


def face_polygons(faces: VisibleFaces, intrinsic: np.ndarray, size_px: tuple[int, int], near_m: float) -> FacePolygons:
    """Clip faces to the near plane, project them, and keep those that cover part of the image."""
    n = len(faces)
    body = np.zeros((n, MAX_VERTICES, 2))
    details = np.zeros((n, MAX_DETAILS, MAX_VERTICES, 2))
    codes = faces.detail_code.copy()
    valid = np.ones(n, bool)
    in_front = faces.corners_camera_m[:, :, 2].min(axis=1) >= near_m
    # The usual case, vectorised: nothing to clip. Quads are padded by repeating their last corner.
    pad = [0, 1, 2, 3] + [3] * (MAX_VERTICES - 4)
    body[in_front] = project_polygon(faces.corners_camera_m[in_front][:, pad], intrinsic)
    details[in_front] = project_polygon(faces.details_camera_m[in_front][:, :, pad], intrinsic)
    for i in np.flatnonzero(~in_front):  # faces crossing the near plane (boxes beside or behind the camera)
        uv, details[i], codes[i] = _clipped_uv(faces, i, intrinsic, near_m)
        valid[i] = uv is not None
        if uv is not None:
            body[i] = uv
    x, y = body[..., 0], body[..., 1]
    area = 0.5 * np.abs(np.sum(x * np.roll(y, -1, axis=1) - np.roll(x, -1, axis=1) * y, axis=1))
    lo = np.maximum(np.floor(body.min(axis=1)), 0).astype(int)
    hi = np.minimum(np.ceil(body.max(axis=1)).astype(int) + 1, np.array(size_px))
    keep = np.flatnonzero(valid & (area >= MIN_AREA_PX2) & np.all(hi > lo, axis=1))
    return FacePolygons(
        face=keep,
        rect_px=np.concatenate([lo[keep], hi[keep]], axis=1),
        inverse_depth_coef=plane_inverse_depth(faces.normal_camera[keep], faces.offset_camera_m[keep], intrinsic),
        body_uv=body[keep],
        details_uv=details[keep],
        detail_code=codes[keep],
        clipped=~in_front[keep],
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
) -> None:
    """Depth-test every face into `inverse_depth`, `rgb` and `instance` in place (nearer = larger 1 / z wins).

    `colour_rgb` (R, N_CODES, 3) uint8 colour of each code on each face, `instance_value` (R,) its instance id;
    `u_px` (W,), `v_px` (H,) float32 pixel coordinates. Small faces go through one vectorised pass, the others
    are filled one by one over their rectangles; both test against the same buffer, so the order is immaterial.
    """
    r = polygons.rect_px
    small = ~polygons.clipped & ((r[:, 2] - r[:, 0]) * (r[:, 3] - r[:, 1]) <= SMALL_RECT_PX2)
    _fill_each(polygons, np.flatnonzero(~small), colour_rgb, instance_value, inverse_depth, rgb, instance, u_px, v_px)
    _fill_small(polygons, np.flatnonzero(small), colour_rgb, instance_value, inverse_depth, rgb, instance)


def _fill_each(polygons, idx, colour_rgb, instance_value, inverse_depth, rgb, instance, u_px, v_px) -> None:
    """One face at a time over its rectangle, masked by its polygon drawn with OpenCV."""
    origin = polygons.rect_px[idx, None, :2].astype(float)
    bodies = np.round((polygons.body_uv[idx] - origin) * _SCALE).astype(np.int32)
    details = np.round((polygons.details_uv[idx] - origin[:, None]) * _SCALE).astype(np.int32)
    codes = polygons.detail_code[idx]
    has_details = codes.any(axis=1).tolist()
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
        if has_details[k]:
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


def _fill_small(polygons, idx, colour_rgb, instance_value, inverse_depth, rgb, instance) -> None:
    """All small, unclipped faces at once: every pixel centre of every rectangle tested against its quad."""
    if not len(idx):
        return
    x0, y0, x1, y1 = polygons.rect_px[idx].T
    w = x1 - x0
    count = w * (y1 - y0)
    per_pixel = lambda a: np.repeat(a, count, axis=0)  # noqa: E731  per-face values onto the face's pixels
    face = per_pixel(np.arange(len(idx)))  # (P,) position in idx of each candidate pixel
    local = np.arange(len(face)) - per_pixel(np.cumsum(count) - count)
    width = per_pixel(w)
    px, py = per_pixel(x0) + local % width, per_pixel(y0) + local // width
    pxf, pyf = px.astype(float), py.astype(float)
    coef = per_pixel(polygons.inverse_depth_coef[idx])
    inv = (coef[:, 0] * pxf + coef[:, 1] * pyf + coef[:, 2]).astype(np.float32)
    keep = _inside(pxf, pyf, per_pixel(_edge_functions(polygons.body_uv[idx, :4]))) & (inv > inverse_depth[py, px])
    face, px, py, inv = face[keep], px[keep], py[keep], inv[keep]
    if not len(face):
        return
    code = np.full(len(face), BODY)
    codes = polygons.detail_code[idx]
    detailed = np.flatnonzero(codes[face].any(axis=1))  # pixels of vehicle faces
    for j in np.flatnonzero(codes.any(axis=0)):  # details in drawing order: later ones win
        on = detailed[codes[face[detailed], j] > 0]
        if len(on):
            edges = _edge_functions(polygons.details_uv[idx, j, :4])[face[on]]
            hit = on[_inside(px[on].astype(float), py[on].astype(float), edges)]
            code[hit] = codes[face[hit], j]
    # Several small faces may share a pixel: keep the nearest (largest 1 / z) of each.
    flat = py * inverse_depth.shape[1] + px
    order = np.lexsort((-inv, flat))
    first = order[np.concatenate([[True], np.diff(flat[order]) != 0])]
    fy, fx = py[first], px[first]
    inverse_depth[fy, fx] = inv[first]
    rgb[fy, fx] = colour_rgb[idx[face[first]], code[first]]
    instance[fy, fx] = instance_value[idx[face[first]]]
