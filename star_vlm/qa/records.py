"""QA records of docs/QA_FORMAT.md for one keyframe of a `PipelineRun`, and the atomic JSONL writer.

Temporal input: the record's `images` are the K frames of `KeyframeMeta.frames` (oldest first); only the last,
the keyframe, carries the marker, one marked image per queried point (shared by its motion and velocity questions;
a file only with `--materialize`, see star_vlm.qa.frames).
"""
from __future__ import annotations

import os
from collections import Counter
from pathlib import Path

import numpy as np

from star_vlm.config import BenchConfig
from star_vlm.labels import MOVING, UNKNOWN
from star_vlm.pipeline import AnnoQueries, RadarQueries
from star_vlm.pipeline_run import KeyframeMeta
from star_vlm.qa.focal import working_intrinsic, working_pixels
from star_vlm.qa.images import ImageStore
from star_vlm.qa.schema import QARecord
from star_vlm.qa.templates import answer, question, round_velocity

QA_FILES = {"radar": "qa_radar.jsonl", "anno": "qa_anno.jsonl", "ego": "qa_ego.jsonl"}


class KeyframeQA:
    """Builds the records of one keyframe; `make` fills in the fields every record shares."""

    def __init__(self, record: KeyframeMeta, split: str, cfg: BenchConfig, images: ImageStore):
        self.record, self.split, self.cfg, self.images = record, split, cfg, images
        self.fmap = images.focal(record.camera)
        self.history = tuple(images.plain(f) for f in record.frames[:-1])
        k = working_intrinsic(record.camera.intrinsic, self.fmap.scale)
        self.intrinsic_px = (float(k[0, 0]), float(k[1, 1]), float(k[0, 2]), float(k[1, 2]))
        self.frame_timestamps_us = tuple(int(f.timestamp_us) for f in record.frames)

    def _keyframe_image(self, pixel: tuple[int, int] | None, name: str) -> str:
        if pixel is None or self.cfg.prompt.pixel_reference == "coords":
            return self.images.plain(self.record.camera)
        return self.images.marked(self.record.camera, pixel, name)

    def make(self, rid: str, task: str, source: str, label: str | float, pixel: tuple[int, int] | None,
             distance_m: float | None, keyframe_image: str, radar_token: str = "", point_index: int = -1,
             instance_token: str = "") -> QARecord:
        images = self.history + (keyframe_image,)
        root = os.path.abspath(self.images.out_dir)
        r = self.record
        return QARecord(
            id=rid, task=task, source=source, split=self.split, label=label,
            question="<image>" * len(images) + question(task, pixel, self.cfg.prompt.pixel_reference),
            answer=answer(task, label), images=tuple(f"{root}/{p}" for p in images), pixel=pixel,
            distance_m=None if distance_m is None else round(float(distance_m), 3),
            scene_token=r.scene_token, sample_token=r.sample_token, camera_token=r.camera.token,
            radar_token=radar_token, point_index=point_index, instance_token=instance_token,
            scene_name=r.scene_name, focal_scale=self.fmap.scale, intrinsic_px=self.intrinsic_px,
            frame_timestamps_us=self.frame_timestamps_us, clean_image=f"{root}/{self.images.plain(self.record.camera)}",
            marker=None if keyframe_image.startswith("images/frames/") else self.cfg.marker,
        )

    def radar(self, q: RadarQueries, counts: Counter) -> list[QARecord]:
        tasks = [t for t in ("motion", "radial_velocity") if t in self.cfg.prompt.tasks]
        idx = np.flatnonzero(q.kept)
        counts["radar_points_projected"] += len(q.kept)
        counts["radar_points_occluded"] += int((~q.kept).sum())
        pixels = working_pixels(q.projected.uv_px[idx], self.fmap)
        out = []
        for k, i in enumerate(idx):  # one record per kept point and task: the output itself, not a hot loop
            sweep_token = self.record.sweep_tokens[int(q.projected.sweep_index[i])]
            row = int(q.projected.pcd_row[i])
            pixel = (int(pixels[k, 0]), int(pixels[k, 1]))
            motion = int(q.labels.motion[i])
            wanted = [t for t in tasks if t != "motion" or motion != UNKNOWN]
            counts["radar_motion_unknown_dyn_prop"] += int("motion" in tasks and motion == UNKNOWN)
            if not wanted:
                continue
            image = self._keyframe_image(pixel, f"radar_{sweep_token}_{row}")
            for task in wanted:
                label = ("moving" if motion == MOVING else "static") if task == "motion" else \
                    round_velocity(q.labels.radial_velocity_mps[i])
                out.append(self.make(f"radar/{self.record.sample_token}/{sweep_token}/{row}/{task}", task, "radar",
                                     label, pixel, q.labels.distance_m[i], image, radar_token=sweep_token,
                                     point_index=row))
        return out

    def anno(self, q: AnnoQueries, counts: Counter) -> list[QARecord]:
        tasks = [t for t in ("motion", "radial_velocity") if t in self.cfg.prompt.tasks]
        counts["anno_boxes"] += len(q.selected)
        counts["anno_boxes_not_in_view"] += int((~q.box_valid).sum())
        counts["anno_boxes_iou_dropped"] += int((q.box_valid & ~q.iou_kept).sum())
        counts["anno_query_outside_image"] += int((q.iou_kept & ~q.query_in_image).sum())
        idx = np.flatnonzero(q.selected)
        pixels = working_pixels(q.query_uv_px[idx], self.fmap)
        out = []
        for k, i in enumerate(idx):
            pixel = (int(pixels[k, 0]), int(pixels[k, 1]))
            motion, radial = int(q.motion[i]), float(q.radial_velocity_mps[i])
            wanted = [t for t in tasks if (t == "motion" and motion != UNKNOWN) or (t == "radial_velocity" and np.isfinite(radial))]
            counts["anno_motion_unknown"] += int("motion" in tasks and motion == UNKNOWN)
            counts["anno_velocity_unknown"] += int("radial_velocity" in tasks and not np.isfinite(radial))
            if not wanted:
                continue
            inst = self.record.instance_tokens[i]
            image = self._keyframe_image(pixel, f"anno_{inst}")
            for task in wanted:
                label = ("moving" if motion == MOVING else "static") if task == "motion" else round_velocity(radial)
                out.append(self.make(f"anno/{self.record.sample_token}/{inst}/{task}", task, "anno", label, pixel,
                                     q.distance_m[i], image, instance_token=inst))
        return out

    def ego(self, speed_mps: float, counts: Counter) -> list[QARecord]:
        if "ego_velocity" not in self.cfg.prompt.tasks:
            return []
        if not np.isfinite(speed_mps):
            counts["ego_velocity_unknown"] += 1
            return []
        return [self.make(f"ego/{self.record.sample_token}/ego_velocity", "ego_velocity", "ego",
                          round_velocity(speed_mps), None, None, self.images.plain(self.record.camera))]


class JsonlWriter:
    """The three QA files, written to temporary names and renamed into place by `commit`."""

    def __init__(self, out_dir: Path):
        self.out_dir = Path(out_dir)
        self.out_dir.mkdir(parents=True, exist_ok=True)
        self._files = {src: open(self.out_dir / (name + ".tmp"), "w", encoding="utf-8") for src, name in QA_FILES.items()}
        self.counts: Counter = Counter()

    def write_text(self, source: str, text: str) -> None:
        """Append JSONL text (whole lines) to the file of `source`."""
        self._files[source].write(text)

    def commit(self) -> None:
        for src, handle in self._files.items():
            handle.close()
            os.replace(self.out_dir / (QA_FILES[src] + ".tmp"), self.out_dir / QA_FILES[src])

    def abort(self) -> None:
        for src, handle in self._files.items():
            handle.close()
            (self.out_dir / (QA_FILES[src] + ".tmp")).unlink(missing_ok=True)
