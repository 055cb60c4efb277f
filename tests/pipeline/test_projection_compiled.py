"""The compiled projections (projection.project_indexed, project_boxes_indexed) against their numpy reference
(project_batch with one matrix per row; boxes_behind_camera + box_corners_m + project_boxes_batch): the same bits,
on random cameras and boxes with the edge cases (behind, across the near plane, outside the image, NaN)."""
import numba
import numpy as np

from star_vlm.data.tables import transform_matrix
from star_vlm.projection import (
    _dot3_blas,
    box_corners_m,
    boxes_behind_camera,
    project_batch,
    project_boxes_batch,
    project_boxes_indexed,
    project_indexed,
)


@numba.njit
def _matmul3_fused(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    out = np.empty((a.shape[0], b.shape[1]))
    for i in range(a.shape[0]):
        for j in range(b.shape[1]):
            out[i, j] = _dot3_blas(a[i, 0], a[i, 1], a[i, 2], b[0, j], b[1, j], b[2, j])
    return out


def _blas_dot3_is_fused() -> bool:
    """Whether numpy's (3, 3) @ (3, 8) float64 matmul gives the bits of projection._dot3_blas here (random
    operands, a third of whose entries round differently without the fused chain)."""
    rng = np.random.default_rng(0)
    a, b = rng.normal(size=(64, 3, 3)) * 100.0, rng.normal(size=(64, 8, 3)).transpose(0, 2, 1) * 1e3
    return bool(np.array_equal(a @ b, np.stack([_matmul3_fused(a[m], np.ascontiguousarray(b[m])) for m in range(64)])))


def _cameras(rng, b: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(B, 4, 4) global -> camera, (B, 3, 3) intrinsics, (B, 2) image sizes."""
    quats = rng.normal(size=(b, 4))
    cams = np.stack([np.linalg.inv(transform_matrix(rng.uniform(-5, 5, 3).tolist(), q.tolist())) for q in quats])
    k = np.tile(np.array([[1266.4, 0.0, 816.3], [0.0, 1266.4, 491.5], [0.0, 0.0, 1.0]]), (b, 1, 1))
    k[:, 0, 0] *= rng.uniform(0.5, 1.5, b)
    k[:, 1, 1] = k[:, 0, 0]
    return cams, k, np.tile([1600.0, 900.0], (b, 1))


def _assert_same_bits(a: np.ndarray, b: np.ndarray) -> None:
    assert a.dtype == b.dtype and a.shape == b.shape
    assert np.array_equal(np.ascontiguousarray(a).view(np.uint8), np.ascontiguousarray(b).view(np.uint8))  # NaN, -0.0


def test_project_indexed_matches_project_batch():
    rng = np.random.default_rng(3)
    cams, k, size = _cameras(rng, 9)
    n = 5000
    points = rng.uniform(-60, 60, size=(n, 3))
    points[:5] = [[np.nan, 0, 0], [0, 0, 0], [1e-300, 0, 0], [np.inf, 1, 1], [0, 0, -0.0]]
    transforms = np.concatenate([cams, cams[:, None].repeat(2, axis=1).reshape(-1, 4, 4)])
    t_row = rng.integers(0, len(transforms), n)
    c_row = rng.integers(0, len(cams), n)
    k[3] = [[1.0, 0, 0], [0, 1.0, 0], [0, 0, 0.0]]  # a zero depth row: every uv of that camera divides by zero
    with np.errstate(invalid="ignore", over="ignore"):
        ref = project_batch(points, transforms[t_row], k[c_row], size[c_row], 1.0, 1.0)
    got = project_indexed(points, transforms, t_row, k, size, c_row, 1.0, 1.0)
    for r, g in zip(ref, got):
        _assert_same_bits(r, g)
    assert 0 < ref[2].sum() < n


def test_project_boxes_indexed_matches_the_numpy_boxes():
    """Equal bits where numpy's BLAS computes the fused dgemm chain (x86-64 OpenBLAS, this machine); elsewhere
    the same boxes to rounding."""
    rng = np.random.default_rng(5)
    cams, k, size_px = _cameras(rng, 7)
    m = 6000
    center = rng.uniform(-40, 40, size=(m, 3))
    size = rng.uniform(0.3, 15.0, size=(m, 3))
    quats = rng.normal(size=(m, 4))
    quats /= np.linalg.norm(quats, axis=1, keepdims=True)
    rotation = np.stack([transform_matrix([0, 0, 0], q.tolist())[:3, :3] for q in quats])
    center[:3], size[3] = np.nan, np.nan  # NaN boxes: never culled, never valid
    row = np.sort(rng.integers(0, len(cams), m))
    ahead = np.flatnonzero(~boxes_behind_camera(center, size, cams[row]))
    xyxy, valid = np.zeros((m, 4)), np.zeros(m, dtype=bool)
    with np.errstate(invalid="ignore"):
        xyxy[ahead], valid[ahead] = project_boxes_batch(box_corners_m(center[ahead], size[ahead], rotation[ahead]),
                                                        cams[row[ahead]], k[row[ahead]], size_px[row[ahead]])
    got_xyxy, got_valid = project_boxes_indexed(center, size, rotation, row, cams, k, size_px)
    if _blas_dot3_is_fused():
        _assert_same_bits(xyxy, got_xyxy)
        _assert_same_bits(valid, got_valid)
    else:
        np.testing.assert_allclose(got_xyxy, xyxy, rtol=0, atol=1e-6)
        assert (got_valid != valid).sum() <= 2  # a box whose extent is a rounding error can flip
    assert 0 < valid.sum() < len(ahead) < m  # culled, projected-but-not-valid and valid boxes all occur
    clipped = valid & ((xyxy[:, 0] == 0) | (xyxy[:, 2] == 1600.0))
    assert clipped.any()  # boxes running off the image edge are clipped on both paths

