"""Checks against the devkit shared by the tiny and the sim tests."""
import numpy as np
from nuscenes.nuscenes import NuScenes

from star_vlm.data.records import KeyframeRecord
from star_vlm.projection import project_sweep


def assert_projection_matches_devkit(nusc: NuScenes, records: list[KeyframeRecord]):
    assert records
    for rec in records:
        sweep = rec.sweeps[0]
        # The devkit reads with its class filters (defaults) as our default config does.
        expected, _, _ = nusc.explorer.map_pointcloud_to_image(sweep.token, rec.camera.token)
        uv, depth, kept = project_sweep(sweep, rec.camera)
        assert kept.sum() == expected.shape[1]
        np.testing.assert_allclose(uv[kept], expected[:2].T, atol=1e-6)
