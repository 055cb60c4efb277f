"""docs/img/lidar_real_vs_sim.jpg: the real scene-0061 CAM_FRONT keyframe with its real LIDAR_TOP sweep projected,
beside a simulated keyframe with its simulated sweep, both drawn by the same function from files on disk.

    .venv/bin/python scripts/lidar_real_vs_sim.py --sim DATAROOT [--sample 2] [--real DIR] [--out FILE]

DATAROOT is a `simradar generate` output (version v1.0-sim); DIR holds real nuScenes tables (sample_data,
calibrated_sensor, ego_pose) and the files they name (default: ../shared/reference/real-nuscenes/scene-0061-keyframe).
Projection as the devkit's `map_pointcloud_to_image`: lidar -> ego (lidar time) -> global -> ego (camera time) ->
camera, points nearer than 1 m dropped; colour by depth (turbo colour map, 0-60 m).
"""
from __future__ import annotations

import argparse
import json
from pathlib import Path

import cv2
import numpy as np
from pyquaternion import Quaternion

REPO = Path(__file__).resolve().parent.parent
REAL = REPO.parent / "shared" / "reference" / "real-nuscenes" / "scene-0061-keyframe"
MIN_DIST_M, MAX_DEPTH_M = 1.0, 60.0
PANEL_PX = (800, 450)


def _matrix(record: dict) -> np.ndarray:
    m = np.eye(4)
    m[:3, :3] = Quaternion(record["rotation"]).rotation_matrix
    m[:3, 3] = record["translation"]
    return m


def _tables(folder: Path) -> dict[str, dict[str, dict]]:
    return {name: {r["token"]: r for r in json.loads((folder / f"{name}.json").read_text())}
            for name in ("sample_data", "calibrated_sensor", "ego_pose")}


def _file(root: Path, filename: str) -> Path:
    """`root/filename`, or `root/<its name>` for the flat reference folder."""
    path = root / filename
    return path if path.is_file() else root / Path(filename).name


def draw_keyframe(files_root: Path, tables: dict, camera_sd: dict, lidar_sd: dict, title: str) -> np.ndarray:
    """The camera image (BGR, PANEL_PX) with the lidar points projected and coloured by depth."""
    image = cv2.imread(str(_file(files_root, camera_sd["filename"])))
    points = np.fromfile(_file(files_root, lidar_sd["filename"]), dtype="<f4").reshape(-1, 5)[:, :3].astype(float)
    cs, ego = tables["calibrated_sensor"], tables["ego_pose"]
    cam_cs = cs[camera_sd["calibrated_sensor_token"]]
    m = (np.linalg.inv(_matrix(cam_cs)) @ np.linalg.inv(_matrix(ego[camera_sd["ego_pose_token"]]))
         @ _matrix(ego[lidar_sd["ego_pose_token"]]) @ _matrix(cs[lidar_sd["calibrated_sensor_token"]]))
    cam = points @ m[:3, :3].T + m[:3, 3]
    keep = cam[:, 2] > MIN_DIST_M
    uv = cam[keep] @ np.asarray(cam_cs["camera_intrinsic"]).T
    uv = uv[:, :2] / uv[:, 2:]
    depth = cam[keep, 2]
    h, w = image.shape[:2]
    inside = (uv[:, 0] >= 0) & (uv[:, 0] < w) & (uv[:, 1] >= 0) & (uv[:, 1] < h)
    uv, depth = uv[inside], depth[inside]
    order = np.argsort(-depth)  # far first, near on top
    shades = cv2.applyColorMap(np.clip(depth[order] / MAX_DEPTH_M * 255, 0, 255).astype(np.uint8)[:, None],
                               cv2.COLORMAP_TURBO)[:, 0]
    for (u, v), colour in zip(uv[order].astype(int), shades):
        cv2.circle(image, (int(u), int(v)), 3, tuple(int(c) for c in colour), -1, lineType=cv2.LINE_AA)
    panel = cv2.resize(image, PANEL_PX, interpolation=cv2.INTER_AREA)
    label = f"{title}: {len(points):,} points, {int(inside.sum()):,} in the image"
    cv2.rectangle(panel, (0, 0), (PANEL_PX[0], 30), (0, 0, 0), -1)
    cv2.putText(panel, label, (10, 21), cv2.FONT_HERSHEY_SIMPLEX, 0.6, (255, 255, 255), 1, cv2.LINE_AA)
    return panel


def _keyframe_pair(tables: dict, sample_token: str) -> tuple[dict, dict]:
    rows = [r for r in tables["sample_data"].values() if r["sample_token"] == sample_token and r["is_key_frame"]]
    camera = next(r for r in rows if "/CAM_FRONT/" in r["filename"])
    lidar = next(r for r in rows if "/LIDAR_TOP/" in r["filename"])
    return camera, lidar


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sim", type=Path, required=True)
    parser.add_argument("--sample", type=int, default=2, help="index of the simulated sample (time order)")
    parser.add_argument("--real", type=Path, default=REAL)
    parser.add_argument("--out", type=Path, default=REPO / "docs" / "img" / "lidar_real_vs_sim.jpg")
    args = parser.parse_args()
    real_tables = _tables(args.real / "tables")
    real_sample = json.loads((args.real / "tables" / "sample.json").read_text())[0]["token"]
    real = draw_keyframe(args.real, real_tables, *_keyframe_pair(real_tables, real_sample), "real scene-0061")
    sim_tables = _tables(args.sim / "v1.0-sim")
    samples = sorted(json.loads((args.sim / "v1.0-sim" / "sample.json").read_text()), key=lambda r: r["timestamp"])
    sim = draw_keyframe(args.sim, sim_tables, *_keyframe_pair(sim_tables, samples[args.sample]["token"]), "simradar")
    ok, data = cv2.imencode(".jpg", np.hstack([real, sim]), [cv2.IMWRITE_JPEG_QUALITY, 85])
    assert ok
    args.out.write_bytes(data.tobytes())
    print(f"wrote {args.out} ({len(data) / 1024:.0f} KB)")


if __name__ == "__main__":
    main()
