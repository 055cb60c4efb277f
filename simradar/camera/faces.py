"""The faces of boxes that a camera can see, in the camera frame, with the painted details of vehicles.

Each face is a planar parallelogram with corners c0..c3 (c0 top-a, c1 top-b, c2 bottom-b, c3 bottom-a for the
vertical faces); a point on it is P(s, h) = c3 + s (c2 - c3) + h (c0 - c3) with s, h in [0, 1] (h = height share).
Details (windows, wheels, lights) are sub-rectangles in (s, h) that share the face's plane; only vehicle faces
have them. What does not change between frames (corners, normals, face centres of static scenery) is computed once
per scenery `Boxes` object: a scene's snapshots share it by reference.
"""
from __future__ import annotations

import dataclasses
import functools
from dataclasses import dataclass

import numpy as np

from simradar.geometry import RigidTransform
from simradar.object_cache import once_per_object
from simradar.world import Boxes

FRONT, REAR, LEFT, RIGHT, TOP, BOTTOM = range(6)
# Corner indices (geometry.box_corners order) of each face, as c0, c1, c2, c3.
FACE_CORNERS = np.array([[0, 1, 5, 4], [2, 3, 7, 6], [3, 0, 4, 7], [1, 2, 6, 5], [0, 1, 2, 3], [4, 5, 6, 7]])

# Colour codes of the pixels of a face (columns of the colour table); 0 is unused.
BODY, WINDOW, LOWER, WHEEL, TAIL_LIGHT, HEAD_LIGHT = 1, 2, 3, 4, 5, 6
N_CODES = 8

CAR, BUS, TRUCK, SCENERY = range(4)

# Details per (body class, face): rows (s0, s1, h0, h1, code). Side faces use the left face's s (s = 1 at the
# front); the right face is mirrored. Drawn in order, later rows over earlier ones.
_D = dict[tuple[int, int], list[tuple[float, float, float, float, int]]]
_DETAILS: _D = {
    (CAR, FRONT): [(0, 1, 0, 0.22, LOWER), (0.1, 0.9, 0.62, 0.9, WINDOW), (0.05, 0.2, 0.38, 0.48, HEAD_LIGHT),
                   (0.8, 0.95, 0.38, 0.48, HEAD_LIGHT)],
    (CAR, REAR): [(0, 1, 0, 0.22, LOWER), (0.12, 0.88, 0.64, 0.9, WINDOW), (0.03, 0.18, 0.42, 0.54, TAIL_LIGHT),
                  (0.82, 0.97, 0.42, 0.54, TAIL_LIGHT)],
    (CAR, LEFT): [(0, 1, 0, 0.2, LOWER), (0.12, 0.27, 0, 0.34, WHEEL), (0.73, 0.88, 0, 0.34, WHEEL),
                  (0.18, 0.82, 0.6, 0.88, WINDOW)],
    (BUS, FRONT): [(0, 1, 0, 0.12, LOWER), (0.05, 0.95, 0.45, 0.9, WINDOW), (0.05, 0.18, 0.15, 0.22, HEAD_LIGHT),
                   (0.82, 0.95, 0.15, 0.22, HEAD_LIGHT)],
    (BUS, REAR): [(0, 1, 0, 0.12, LOWER), (0.15, 0.85, 0.62, 0.86, WINDOW), (0.03, 0.14, 0.2, 0.34, TAIL_LIGHT),
                  (0.86, 0.97, 0.2, 0.34, TAIL_LIGHT)],
    (BUS, LEFT): [(0, 1, 0, 0.12, LOWER), (0.08, 0.16, 0, 0.22, WHEEL), (0.78, 0.86, 0, 0.22, WHEEL),
                  (0.04, 0.96, 0.5, 0.86, WINDOW)],
    (TRUCK, FRONT): [(0, 1, 0, 0.16, LOWER), (0.08, 0.92, 0.5, 0.74, WINDOW), (0.05, 0.18, 0.2, 0.27, HEAD_LIGHT),
                     (0.82, 0.95, 0.2, 0.27, HEAD_LIGHT)],
    (TRUCK, REAR): [(0, 1, 0, 0.14, LOWER), (0.03, 0.14, 0.16, 0.23, TAIL_LIGHT), (0.86, 0.97, 0.16, 0.23, TAIL_LIGHT)],
    (TRUCK, LEFT): [(0, 1, 0, 0.14, LOWER), (0.06, 0.16, 0, 0.24, WHEEL), (0.22, 0.32, 0, 0.24, WHEEL),
                    (0.84, 0.93, 0, 0.24, WHEEL), (0.83, 0.97, 0.5, 0.72, WINDOW)],
}
MAX_DETAILS = 5


def _detail_templates() -> np.ndarray:
    """(4 classes, 6 faces, MAX_DETAILS, 5) rows (s0, s1, h0, h1, code); code 0 marks an unused row."""
    out = np.zeros((4, 6, MAX_DETAILS, 5))
    for (cls, face), rows in _DETAILS.items():
        out[cls, face, : len(rows)] = rows
        if face == LEFT:
            mirrored = [(1 - s1, 1 - s0, h0, h1, code) for s0, s1, h0, h1, code in rows]
            out[cls, RIGHT, : len(rows)] = mirrored
    return out


DETAIL_TEMPLATES = _detail_templates()
HAS_DETAILS = DETAIL_TEMPLATES[..., 4].any(axis=-1)  # (4 classes, 6 faces)


@functools.lru_cache(maxsize=256)
def body_class(category: str) -> int:
    """Look class of a box from its category name."""
    if not category.startswith("vehicle."):
        return SCENERY
    if category.startswith("vehicle.bus"):
        return BUS
    if category.startswith(("vehicle.truck", "vehicle.trailer", "vehicle.construction")):
        return TRUCK
    return CAR


@dataclass(frozen=True)
class BoxFaceGeometry:
    """What face selection needs of N boxes, global frame."""

    corners_global_m: np.ndarray  # (N, 8, 3) geometry.box_corners order
    normals_global: np.ndarray  # (N, 6, 3) outward unit normals, FRONT .. BOTTOM
    face_center_global_m: np.ndarray  # (N, 6, 3)
    body_class: np.ndarray  # (N,) CAR .. SCENERY
    open_face: np.ndarray  # (N, 6) bool: False for faces glued to a face of another box (never visible)

    @staticmethod
    def concatenate(parts: "list[BoxFaceGeometry]") -> "BoxFaceGeometry":
        fields = BoxFaceGeometry.__dataclass_fields__
        return BoxFaceGeometry(*(np.concatenate([getattr(p, f) for p in parts]) for f in fields))


def _face_normals_global(yaw_rad: np.ndarray) -> np.ndarray:
    """(N, 6, 3) outward unit normals of the six faces of boxes with these yaws."""
    c, s, z = np.cos(yaw_rad), np.sin(yaw_rad), np.zeros_like(yaw_rad)
    one = np.ones_like(yaw_rad)
    return np.stack(
        [np.stack(v, axis=-1) for v in ((c, s, z), (-c, -s, z), (-s, c, z), (s, -c, z), (z, z, one), (z, z, -one))],
        axis=1,
    )


def box_face_geometry(boxes: Boxes) -> BoxFaceGeometry:
    """Corners, face normals, face centres and look class of `boxes`."""
    normals = _face_normals_global(np.asarray(boxes.yaw_global_rad, dtype=float))
    half = np.asarray(boxes.size_wlh_m, dtype=float)[:, [1, 1, 0, 0, 2, 2]] * 0.5  # (N, 6) centre -> face distance
    centres = np.asarray(boxes.center_global_m, dtype=float)[:, None, :] + normals * half[..., None]
    classes = np.array([body_class(c) for c in boxes.category], dtype=int)
    return BoxFaceGeometry(boxes.corners_global_m.reshape(-1, 8, 3), normals, centres, classes,
                           np.ones((len(boxes), 6), bool))


def glued_faces(boxes: Boxes, geometry: BoxFaceGeometry, tol_m: float = 1e-6) -> np.ndarray:
    """(N, 6) bool: vertical faces that coincide with a vertical face of another box, outward normals opposite
    (the joint faces of consecutive guardrail segments). Such a face lies inside the union of the two solids,
    so no ray reaches it before another face of one of them: dropping it leaves the z-buffer unchanged."""
    n = len(boxes)
    size = np.asarray(boxes.size_wlh_m, dtype=float)
    extent = np.stack([size[:, 0], size[:, 0], size[:, 1], size[:, 1]], axis=1)  # (N, 4) horizontal side of faces
    rows = np.concatenate([geometry.face_center_global_m[:, :4], extent[..., None], np.repeat(size[:, None, 2:], 4, 1)],
                          axis=-1).reshape(-1, 5)  # centre, horizontal side, height per vertical face
    _, group, count = np.unique(np.round(rows / tol_m).astype(np.int64), axis=0, return_inverse=True,
                                return_counts=True)
    glued = np.zeros(4 * n, bool)
    pair = np.flatnonzero(count[group.ravel()] == 2)
    if len(pair):
        order = pair[np.argsort(group.ravel()[pair], kind="stable")].reshape(-1, 2)  # the two faces of each spot
        normals = geometry.normals_global[:, :4].reshape(-1, 3)
        opposite = np.einsum("pk,pk->p", normals[order[:, 0]], normals[order[:, 1]]) < -1.0 + 1e-9
        glued[order[opposite].ravel()] = True
    return np.concatenate([glued.reshape(n, 4), np.zeros((n, 2), bool)], axis=1)


@once_per_object
def cached_box_face_geometry(boxes: Boxes) -> BoxFaceGeometry:
    """`box_face_geometry(boxes)` for boxes that never change (static scenery), their glued faces closed, once per
    Boxes object (read-only)."""
    geometry = box_face_geometry(boxes)
    geometry = dataclasses.replace(geometry, open_face=~glued_faces(boxes, geometry))
    for f in BoxFaceGeometry.__dataclass_fields__:
        getattr(geometry, f).flags.writeable = False
    return geometry


@dataclass(frozen=True)
class VisibleFaces:
    """F box faces that face the camera, camera frame; G of them (vehicle faces) carry painted details."""

    box_index: np.ndarray  # (F,) index into the Boxes they came from
    face_type: np.ndarray  # (F,) FRONT .. BOTTOM
    corners_camera_m: np.ndarray  # (F, 4, 3) c0..c3
    normal_global: np.ndarray  # (F, 3) outward unit normal, global frame
    normal_camera: np.ndarray  # (F, 3) outward unit normal, camera frame
    offset_camera_m: np.ndarray  # (F,) d of the face plane n . p = d in the camera frame (< 0 when it faces the camera)
    center_depth_m: np.ndarray  # (F,) camera-frame z of the face centre
    detailed: np.ndarray  # (G,) indices of the faces with details
    details_camera_m: np.ndarray  # (G, MAX_DETAILS, 4, 3) detail quads on those faces
    detail_code: np.ndarray  # (G, MAX_DETAILS) colour codes, 0 = none

    def __len__(self) -> int:
        return len(self.box_index)


def visible_faces(
    boxes: Boxes,
    camera_from_global: RigidTransform,
    intrinsic: np.ndarray,
    size_px: tuple[int, int],
    near_m: float,
    geometry: BoxFaceGeometry | None = None,
) -> VisibleFaces:
    """Faces of `boxes` that face the camera and may fall in the image (boxes outside the view frustum dropped).

    `geometry` is `box_face_geometry(boxes)` when the caller has it (cached for scenery)."""
    geometry = box_face_geometry(boxes) if geometry is None else geometry
    width_px, height_px = size_px
    rot, shift = camera_from_global.rotation, camera_from_global.translation_m
    corners_camera = geometry.corners_global_m @ rot.T + shift  # (N, 8, 3)
    x, y, z = np.ascontiguousarray(corners_camera.transpose(2, 1, 0))  # each (8, N): numpy reduces short rows slowly
    fx, fy, cx, cy = intrinsic[0, 0], intrinsic[1, 1], intrinsic[0, 2], intrinsic[1, 2]
    # A box is outside the frustum when all its corners are beyond one of its planes (through the optical centre).
    outside = (
        np.all(z < near_m, axis=0)
        | np.all(fx * x + (cx + 1.0) * z < 0, axis=0)
        | np.all(fx * x + (cx - width_px) * z > 0, axis=0)
        | np.all(fy * y + (cy + 1.0) * z < 0, axis=0)
        | np.all(fy * y + (cy - height_px) * z > 0, axis=0)
    )
    inside = np.flatnonzero(~outside)
    normals = geometry.normals_global[inside]
    camera_global = -rot.T @ shift
    facing = np.einsum("nfk,nfk->nf", normals, geometry.face_center_global_m[inside] - camera_global) < -1e-9
    facing &= geometry.open_face[inside]
    local, face_type = np.nonzero(facing)
    box_index = inside[local]

    corners = corners_camera[box_index[:, None], FACE_CORNERS[face_type]]  # (F, 4, 3)
    normal_global = normals[local, face_type]
    normal_camera = normal_global @ rot.T
    offset = np.einsum("fk,fk->f", normal_camera, corners[:, 0])
    classes = geometry.body_class[box_index]
    detailed = np.flatnonzero(HAS_DETAILS[classes, face_type])
    templates = DETAIL_TEMPLATES[classes[detailed], face_type[detailed]]  # (G, D, 5)
    s0, s1, h0, h1 = (templates[..., k][..., None, None] for k in range(4))  # (G, D, 1, 1)
    s = np.concatenate([s0, s1, s1, s0], axis=2)  # (G, D, 4, 1): quad corners (s0,h1) (s1,h1) (s1,h0) (s0,h0)
    h = np.concatenate([h1, h1, h0, h0], axis=2)
    c0, c2, c3 = (corners[detailed][:, None, None, k] for k in (0, 2, 3))
    return VisibleFaces(
        box_index=box_index,
        face_type=face_type,
        corners_camera_m=corners,
        normal_global=normal_global,
        normal_camera=normal_camera,
        offset_camera_m=offset,
        center_depth_m=np.mean(corners[:, :, 2].T, axis=0),
        detailed=detailed,
        details_camera_m=c3 + s * (c2 - c3) + h * (c0 - c3),
        detail_code=templates[..., 4].astype(int),
    )
