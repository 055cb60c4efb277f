"""Render one camera frame of a WorldSnapshot: RGB, exact depth along the optical axis and instance ids.

Per frame (what is constant per camera comes from `background.camera_constants`):
  1. RGB = the shaded background (sky, off-road ground), then the road and its markings from their polygons;
  2. inverse-depth buffer = the ground plane's, then every visible box face depth-tested into it, writing its
     colours and instance id where it is nearest (raster.py: a true z-buffer, independent of drawing order);
  3. depth = 1 / inverse depth (0 where nothing), then the frame's exposure and sensor noise.
Steps 1 and 3 run as two compiled full-frame passes, and step 2 merges large faces compiled (simradar.camera.fast),
when numba is installed, else with numpy/OpenCV, the reference (`use_numba=False`): the same images, RGB to 1 DN
(tests/camera/test_camera_fast.py).
"""
from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import cv2
import numpy as np

from simradar.camera import fast
from simradar.camera.background import camera_constants
from simradar.camera.config import CameraConfig
from simradar.camera.faces import BoxFaceGeometry, box_face_geometry, cached_box_face_geometry, visible_faces
from simradar.camera.ground import marking_mask, road_mask
from simradar.camera.texture import add_ground_grain, grain_levels
from simradar.camera.pinhole import camera_from_global
from simradar.camera.raster import face_polygons, rasterise
from simradar.camera.shading import draw_light, face_colours
from simradar.object_cache import once_per_object
from simradar.world import Boxes, WorldSnapshot

MAX_INSTANCE = int(np.iinfo(np.uint16).max)


class InstanceIndexError(ValueError):
    """`instance_index` lacks a box of the snapshot or maps it outside 1..65535."""


@dataclass(frozen=True)
class CameraFrame:
    """One camera image with its exact truth, all (H, W) on the image's pixel grid."""

    timestamp_us: int
    rgb: np.ndarray  # (H, W, 3) uint8
    depth_m: np.ndarray  # (H, W) float32 depth along the optical axis, 0 where no surface (sky)
    instance: np.ndarray  # (H, W) uint16, 0 = none (ground, sky), else instance_index[box id]


def _instance_values(ids: tuple[str, ...], instance_index: Mapping[str, int]) -> np.ndarray:
    missing = [i for i in ids if i not in instance_index]
    if missing:
        raise InstanceIndexError(f"instance_index has no entry for box ids {missing[:5]} ({len(missing)} missing)")
    values = np.array([instance_index[i] for i in ids], dtype=np.int64)
    bad = (values < 1) | (values > MAX_INSTANCE)
    if bad.any():
        first = ids[int(np.argmax(bad))]
        raise InstanceIndexError(f"instance_index values must be in 1..{MAX_INSTANCE}; box {first!r}")
    return values


@once_per_object
def _static_is_vehicle(boxes: Boxes) -> np.ndarray:
    """`Boxes.is_vehicle` of a scene's static scenery, once per Boxes object (read-only)."""
    flags = boxes.is_vehicle
    flags.flags.writeable = False
    return flags


def render_frame(
    snapshot: WorldSnapshot, camera: CameraConfig, rng: np.random.Generator, instance_index: Mapping[str, int],
    use_numba: bool = True,
) -> CameraFrame:
    """Render `snapshot` as seen by `camera`; `rng` drives this frame's light, colour jitter and noise.

    `use_numba=False` forces the numpy/OpenCV reference of the full-frame passes (same random draws)."""
    compiled = use_numba and fast.AVAILABLE
    const = camera_constants(camera)
    render = camera.render
    size = (camera.width_px, camera.height_px)
    k = camera.intrinsic
    to_camera = camera_from_global(snapshot.ego, camera)
    boxes = snapshot.all_boxes
    instances = _instance_values(boxes.ids, instance_index)
    light = draw_light(render, np.r_[snapshot.vehicles.is_vehicle, _static_is_vehicle(snapshot.scenery)], rng)
    noise_dy, noise_dx = rng.integers(0, 1 + np.subtract(const.noise_tile.shape[:2], size[::-1])) if (
        const.noise_tile is not None) else (0, 0)

    # 1. Background and road (drawn in the rows that have ground: the camera matrix shifted to that band).
    row0 = const.ground_row0
    band_size, band_k = (size[0], size[1] - row0), k - np.array([[0, 0, 0], [0, 0, row0], [0, 0, 0]])
    road = road_mask(snapshot.road, to_camera, band_k, band_size, render.near_plane_m)
    markings = marking_mask(snapshot.road, to_camera, band_k, band_size, render.near_plane_m, render.marking_range_m)
    if compiled:
        rgb = np.empty_like(const.background_rgb)
        fast.ground_pass(rgb, const.background_rgb, const.asphalt_rgb, const.marking_rgb, road, markings, row0,
                         grain_levels(snapshot.ego, camera))
    else:
        rgb = const.background_rgb.copy()
        band = rgb[row0:]
        cv2.copyTo(const.asphalt_rgb[row0:], road, band)
        cv2.copyTo(const.marking_rgb[row0:], markings, band)
        add_ground_grain(rgb, snapshot.ego, camera)

    # 2. Boxes through the z-buffer (inverse depth: nearer is larger; the ground's is the start).
    inverse_depth = np.empty_like(const.ground_inverse_depth)
    inverse_depth[:row0] = 0.0  # no ground above its first row: only the rows below are read
    inverse_depth[row0:] = const.ground_inverse_depth[row0:]
    instance = np.zeros(size[::-1], np.uint16)
    geometry = BoxFaceGeometry.concatenate(
        [box_face_geometry(snapshot.vehicles), cached_box_face_geometry(snapshot.scenery)])  # scenery: once a scene
    faces = visible_faces(boxes, to_camera, k, size, render.near_plane_m, geometry)
    polygons = face_polygons(faces, k, size, render.near_plane_m)
    colours = face_colours(faces, boxes.color_rgb, light, render, polygons.face)
    values = instances[faces.box_index[polygons.face]]
    rasterise(polygons, colours, values, inverse_depth, rgb, instance, const.u_px, const.v_px, compiled)

    # 3. Depth, exposure, noise.
    if compiled:
        depth = np.empty_like(inverse_depth)
        fast.finish_pass(rgb, inverse_depth, depth, light.exposure, const.noise_tile, noise_dy, noise_dx,
                         const.noise_offset_dn)
        return CameraFrame(snapshot.timestamp_us, rgb, depth, instance)
    depth = cv2.divide(1.0, inverse_depth)  # 1 / 0 gives inf: sky, set to 0 next
    cv2.threshold(depth, float(np.finfo(np.float32).max), 0.0, cv2.THRESH_TOZERO_INV, dst=depth)
    if const.noise_tile is not None:  # one pass: exposure * rgb + noise (the tile's mean is taken off)
        noise = const.noise_tile[noise_dy : noise_dy + size[1], noise_dx : noise_dx + size[0]]
        cv2.addWeighted(rgb, light.exposure, noise, 1.0, -float(const.noise_offset_dn), dst=rgb)
    else:
        cv2.convertScaleAbs(rgb, dst=rgb, alpha=light.exposure)
    return CameraFrame(snapshot.timestamp_us, rgb, depth, instance)
