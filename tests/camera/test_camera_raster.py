"""The z-buffer's building blocks against closed forms: pixel spans of quads against a direct half-plane test of
every pixel centre, glued guardrail joints against the solid they form, and the two fill paths against each other."""
import numpy as np
import pytest

from simradar.camera import raster
from simradar.camera.config import CameraConfig
from simradar.camera.faces import FRONT, REAR, box_face_geometry, cached_box_face_geometry, glued_faces
from simradar.camera.render import render_frame

from camera_scenes import boxes, ego, index_of, snapshot

CAM = CameraConfig()


def _random_convex_quads(rng: np.random.Generator, n: int) -> np.ndarray:
    """(n, 4, 2) convex quads in pixels: points on an ellipse at sorted random angles, random orientation sense."""
    angles = np.sort(rng.uniform(0, 2 * np.pi, (n, 4)), axis=1)
    radius = rng.uniform(0.5, 12.0, (n, 2))
    centre = rng.uniform(20, 60, (n, 2))
    quads = centre[:, None] + radius[:, None] * np.stack([np.cos(angles), np.sin(angles)], -1)
    flip = rng.random(n) < 0.5
    quads[flip] = quads[flip, ::-1]
    return quads


def test_row_spans_are_exactly_the_pixel_centres_inside_each_quad():
    rng = np.random.default_rng(3)
    quads = _random_convex_quads(rng, 300)
    quads[:20, :, 1] = np.round(quads[:20, :, 1])  # some edges exactly level (A = 0), some vertices on pixel rows
    rect = np.concatenate([np.floor(quads.min(1)), np.ceil(quads.max(1)) + 1], axis=1).astype(int)
    quad, y, x0, count = raster._row_spans(quads, rect)
    for q in range(len(quads)):
        xs, ys = np.meshgrid(np.arange(rect[q, 0], rect[q, 2]), np.arange(rect[q, 1], rect[q, 3]))
        p = np.stack([xs.ravel(), ys.ravel()], -1).astype(float)
        a, b = quads[q], np.roll(quads[q], -1, axis=0)
        cross = (b[:, 0] - a[:, 0]) * (p[:, None, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (p[:, None, 0] - a[:, 0])
        sense = np.sign(np.sum(a[:, 0] * b[:, 1] - b[:, 0] * a[:, 1]))
        margin = np.min(cross * sense, axis=1) / np.max(np.hypot(*(b - a).T))  # signed distance-like, >= 0 inside
        inside = {tuple(v) for v in p[margin > 1e-9].astype(int)}
        unsure = {tuple(v) for v in p[np.abs(margin) <= 1e-9].astype(int)}  # on an edge: either answer is right
        mine = {(x, yy) for k in np.flatnonzero(quad == q) for x in range(x0[k], x0[k] + count[k]) for yy in [y[k]]}
        assert inside <= mine <= inside | unsure, q


def _rail(segments: list[tuple[float, float, float]]) -> list[dict]:
    """Guardrail boxes 0.2 m wide, 0.3 m tall, from (x_start, length, yaw) rows, at y = -4 m."""
    rows = []
    for j, (x, length, yaw) in enumerate(segments):
        c = np.array([x, -4.0]) + 0.5 * length * np.array([np.cos(yaw), np.sin(yaw)])
        rows.append(dict(id=f"scenery/guardrail/{j:04d}", category="static.guardrail", center=(*c, 0.6),
                         size=(0.2, length, 0.3), yaw=yaw, color=(175, 178, 182)))
    return rows


def test_joint_faces_of_abutting_segments_are_glued_and_gaps_or_kinks_are_not():
    scenery = boxes(_rail([(10.0, 4.0, 0.0), (14.0, 4.0, 0.0), (18.01, 4.0, 0.0)]))
    glued = glued_faces(scenery, box_face_geometry(scenery))
    assert glued[0, FRONT] and glued[1, REAR]  # 10..14 meets 14..18
    assert not glued[1, FRONT] and not glued[2, REAR]  # a 1 cm gap
    assert glued.sum() == 2
    kinked = boxes(_rail([(10.0, 4.0, 0.0), (14.0, 4.0, 0.05)]))  # a bend: the end faces are not the same rectangle
    assert not glued_faces(kinked, box_face_geometry(kinked)).any()


def test_glued_joints_do_not_change_the_solid_the_camera_sees(monkeypatch):
    """Four abutting segments render like one box of their total length (the same solid), joints aside."""
    monkeypatch.setattr(raster, "SMALL_AREA_PX2", 0)  # both through the same (per-face) fill
    pieces = snapshot(scenery=boxes(_rail([(8.0 + 4 * k, 4.0, 0.0) for k in range(4)])), ego_state=ego())
    whole = snapshot(scenery=boxes(_rail([(8.0, 16.0, 0.0)])), ego_state=ego())
    assert not cached_box_face_geometry(pieces.scenery).open_face.all()
    a = render_frame(pieces, CAM, np.random.default_rng(0), index_of(pieces))
    b = render_frame(whole, CAM, np.random.default_rng(0), index_of(whole))
    covered = (a.instance > 0) & (b.instance > 0)
    seams = (a.instance > 0) != (b.instance > 0)  # polygon edges rounded at the joints
    assert covered.sum() > 5000 and seams.sum() < 0.01 * covered.sum()
    rel = np.abs(a.depth_m[covered] - b.depth_m[covered]) / b.depth_m[covered]
    assert np.mean(rel > 1e-5) < 0.005  # the same planes: only stair steps along the rail's edges differ
    assert rel.max() < 0.03


@pytest.mark.parametrize("distance_m, same_colour_share", [(15.0, 0.97), (60.0, 0.85)])
def test_vectorised_and_per_face_fills_agree_inside_faces(distance_m, same_colour_share, monkeypatch):
    """The same car through the small-face pass and the OpenCV pass: identical depth and instance away from edges."""
    snap = snapshot(boxes([dict(id="car", center=(distance_m, 0.8, 0.75), yaw=0.4)]), ego_state=ego())
    frames = []
    for small_px2 in (0, 10**9):  # everything per face, everything vectorised
        monkeypatch.setattr(raster, "SMALL_AREA_PX2", small_px2)
        frames.append(render_frame(snap, CAM, np.random.default_rng(0), index_of(snap)))
    a, b = frames
    differ = (a.instance != b.instance) | (np.abs(a.depth_m - b.depth_m) > 1e-6 * np.maximum(a.depth_m, 1))
    covered = (a.instance > 0).sum()
    assert covered > 100
    # Only edge pixels may differ (OpenCV's sub-pixel polygon rule vs pixel centres): at most one perimeter.
    assert differ.sum() <= 2 * np.sqrt(covered) * 4
    # The colours of details (windows, lights) come out the same on both paths but on the details' edges.
    same = ~differ & (a.instance > 0)
    assert np.mean(np.all(np.abs(a.rgb[same].astype(int) - b.rgb[same]) <= 1, axis=1)) > same_colour_share


@pytest.mark.skipif(not raster.fast.AVAILABLE, reason="numba not installed")
@pytest.mark.parametrize("small_px2", [raster.SMALL_AREA_PX2, 10**9])
def test_compiled_small_face_fill_matches_the_numpy_pass_exactly(small_px2, monkeypatch):
    """`fast.small_merge` against `_fill_small` on a highway (the usual split, then every unclipped face small, so
    that near cars with their windows, wheels and lights go through it too): identical buffers, bit for bit."""
    from camera_scenes import highway

    monkeypatch.setattr(raster, "SMALL_AREA_PX2", small_px2)
    snap = highway(n_vehicles=40, n_guardrail=200, seed=5)
    captured = []
    real = raster._fill_small
    monkeypatch.setattr(raster, "_fill_small", lambda *a: captured.append(a) or real(*a))
    render_frame(snap, CAM, np.random.default_rng(0), index_of(snap), use_numba=False)
    polygons, idx, detail_row, colours, values, inverse_depth, rgb, instance = captured[0]
    assert len(idx) > 200 and (detail_row[idx] >= 0).sum() > 20  # many faces, some of them with details
    rng = np.random.default_rng(1)  # a non-empty buffer to test against: some pixels nearer than any face
    start = (inverse_depth * rng.choice([0.0, 1.0, 1e3], inverse_depth.shape, p=[0.6, 0.3, 0.1])).astype(np.float32)
    out = []
    for fill in (real, raster._fill_small_compiled):
        buffers = (start.copy(), np.zeros_like(rgb), np.zeros_like(instance))
        fill(polygons, idx, detail_row, colours, values, *buffers)
        out.append(buffers)
    for reference, compiled in zip(*out):
        np.testing.assert_array_equal(compiled, reference)
    assert (out[0][2] > 0).sum() > 1000
