"""`SharedLidarSource`: a `LidarSource` that keeps every batch's projected LIDAR_TOP sweeps, so that the audit's
filters read the lidar the pipeline already read (the pipeline asks batch by batch, the audit for the whole run).

A request whose keyframes are, in order, the keyframes of batches asked before (same sample and camera tokens, same
setting) is answered by concatenating those batches' points, their keyframe indices shifted; any other request is
read as usual and kept. A keyframe's projected lidar depends only on its own sample, camera and boxes, so the
answer is the same arrays a fresh read gives.
"""
from __future__ import annotations

import numpy as np

from star_vlm.data.batch import KeyframeBatch
from star_vlm.data.lidar import LidarBatch, LidarSource


class SharedLidarSource(LidarSource):
    """LidarSource with a memory of its answers, per (keyframe tokens, sweeps, move_with_boxes)."""

    def __init__(self, nusc, **kwargs):
        super().__init__(nusc, **kwargs)
        self._kept: dict[tuple, list[tuple[tuple, LidarBatch]]] = {}  # setting -> (tokens, answer), in order asked

    def project(self, batch: KeyframeBatch, sweeps: int = 1, move_with_boxes: bool = False) -> LidarBatch:
        tokens = tuple(zip(batch.sample_tokens, batch.camera_tokens))
        kept = self._kept.setdefault((sweeps, move_with_boxes), [])
        by_first = {t[0]: (t, answer) for t, answer in kept if t}
        parts, pos = [], 0
        while pos < len(tokens) and tokens[pos] in by_first:
            known, answer = by_first[tokens[pos]]
            if tokens[pos:pos + len(known)] != known:
                break
            parts.append((pos, answer))
            pos += len(known)
        if pos == len(tokens) and parts:
            return _concatenate(parts, len(tokens))
        answer = super().project(batch, sweeps, move_with_boxes)
        kept.append((tokens, answer))
        return answer


def _concatenate(parts: list[tuple[int, LidarBatch]], keyframes: int) -> LidarBatch:
    """One LidarBatch of the parts, part i's keyframes starting at its offset."""
    has = np.zeros(keyframes, dtype=bool)
    for offset, p in parts:
        has[offset:offset + len(p.has_lidar)] = p.has_lidar
    return LidarBatch(np.concatenate([p.uv_px for _, p in parts]), np.concatenate([p.depth_m for _, p in parts]),
                      np.concatenate([p.height_ego_m for _, p in parts]),
                      np.concatenate([p.keyframe + offset for offset, p in parts]), has)
