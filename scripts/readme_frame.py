"""The README picture: a CAM_FRONT keyframe of a simulated export with its RADAR_FRONT points projected by the
devkit (`map_pointcloud_to_image`, default radar filters), red nearer than 30 m, yellow farther.

    python scripts/readme_frame.py DATAROOT [--version v1.0-sim] [--sample K] [--out docs/img/frame_with_radar.png]
"""
from __future__ import annotations

import argparse
from pathlib import Path

import cv2
import numpy as np
from nuscenes.nuscenes import NuScenes

NEAR_M = 30.0
NEAR_BGR, FAR_BGR = (40, 40, 230), (40, 220, 250)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("dataroot")
    parser.add_argument("--version", default="v1.0-sim")
    parser.add_argument("--sample", type=int, default=10, help="index of the sample in the sample table")
    parser.add_argument("--out", type=Path, default=Path("docs/img/frame_with_radar.png"))
    args = parser.parse_args()
    nusc = NuScenes(version=args.version, dataroot=args.dataroot, verbose=False)
    sample = nusc.sample[args.sample]
    camera, radar = sample["data"]["CAM_FRONT"], sample["data"]["RADAR_FRONT"]
    points_uv, depth_m, image = nusc.explorer.map_pointcloud_to_image(radar, camera)
    bgr = cv2.cvtColor(np.asarray(image), cv2.COLOR_RGB2BGR)
    for (u, v), d in zip(points_uv[:2].T, depth_m):
        cv2.circle(bgr, (int(round(u)), int(round(v))), 7, NEAR_BGR if d < NEAR_M else FAR_BGR, -1, cv2.LINE_AA)
    small = cv2.resize(bgr, (bgr.shape[1] // 2, bgr.shape[0] // 2), interpolation=cv2.INTER_AREA)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    cv2.imwrite(str(args.out), small)
    print(f"{args.out}: sample {sample['token']}, {points_uv.shape[1]} radar points")


if __name__ == "__main__":
    main()
