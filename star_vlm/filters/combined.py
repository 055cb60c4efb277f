"""Filter `combined`, designed from what the truth shows (docs/FILTERS.md): the points the camera cannot see are
scenery and bodies behind annotated vehicles, returns from under a body, ghosts and clutter, and the scenery hidden
by unannotated surfaces. Each cause has its own test, and a point is kept only if every test keeps it:
`boxes` (behind a box it is not on), `doppler` (velocity matches nothing), and `lidar_depth` (a nearer lidar
surface) where the sample has LIDAR_TOP (`use_lidar: auto`), always (`always`: a sample without lidar keeps its
points for that test) or never. A 2-D radar reports no height, so a wall seen over a parked car projects onto the
car; the truth shows such points are strong returns (median 13.5 dBsm in urban against 6.5 dBsm for the hidden
points `boxes` drops), so `boxes` does not judge returns of at least `strong_return_rcs_dbsm`.
"""
from __future__ import annotations

import numpy as np

from star_vlm.config import CombinedParams
from star_vlm.data.pcd import COL
from star_vlm.filters.boxes import boxes_keep
from star_vlm.filters.doppler import doppler_keep
from star_vlm.filters.inputs import FilterInputs
from star_vlm.filters.lidar_rules import lidar_depth_keep


def combined_keep(inputs: FilterInputs, params: CombinedParams) -> np.ndarray:
    boxes = boxes_keep(inputs, params.boxes)
    if params.strong_return_rcs_dbsm is not None:
        boxes |= inputs.points[:, COL["rcs"]] >= params.strong_return_rcs_dbsm
    keep = boxes & doppler_keep(inputs, params.doppler)
    if params.use_lidar == "always" or (params.use_lidar == "auto" and inputs.lidar_source is not None):
        keep &= lidar_depth_keep(inputs, params.lidar_depth)
    return keep
