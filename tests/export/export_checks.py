"""Dataset checks shared by the writer and the end-to-end tests: nuScenes schema, chains and pointers."""
from __future__ import annotations

import json
from pathlib import Path

from simradar.export.schema import TABLE_FIELDS


def tables(root: Path) -> dict[str, list[dict]]:
    return {name: json.loads((root / "v1.0-sim" / f"{name}.json").read_text()) for name in TABLE_FIELDS}


def _check_chain(rows: list[dict], by_token: dict[str, dict]) -> None:
    """prev/next are mutual, start and end with '', and visit rows in increasing timestamp."""
    heads = [r for r in rows if r["prev"] == ""]
    assert len(heads) == 1
    seen, row = [], heads[0]
    while True:
        seen.append(row["token"])
        if row["next"] == "":
            break
        nxt = by_token[row["next"]]
        assert nxt["prev"] == row["token"]
        if "timestamp" in row:
            assert nxt["timestamp"] > row["timestamp"]
        row = nxt
    assert sorted(seen) == sorted(r["token"] for r in rows)


def check_schema(root: Path) -> None:
    """Every table exists, has rows with exactly the schema's fields and unique tokens."""
    for name, rows in tables(root).items():
        assert rows, name
        for row in rows:
            assert set(row) == set(TABLE_FIELDS[name]), name
        assert len({r["token"] for r in rows}) == len(rows), name


def check_chains(root: Path) -> None:
    """prev/next chains of sample, sample_data per channel and sample_annotation; pointers; one ego_pose per sample_data."""
    t = tables(root)
    sd = {r["token"]: r for r in t["sample_data"]}
    sensors = {r["token"]: r for r in t["sensor"]}
    calib = {r["token"]: r for r in t["calibrated_sensor"]}
    samples = {r["token"]: r for r in t["sample"]}
    _check_chain(t["sample"], samples)
    for channel in sorted({r["channel"] for r in t["sensor"]}):  # CAM_FRONT, RADAR_FRONT (and LIDAR_TOP)
        rows = [r for r in t["sample_data"] if sensors[calib[r["calibrated_sensor_token"]]["sensor_token"]]["channel"] == channel]
        _check_chain(rows, sd)
        keys = [r for r in rows if r["is_key_frame"]]
        assert sorted(r["sample_token"] for r in keys) == sorted(samples)  # one keyframe per sample and channel
        for r in rows:
            folder = "samples" if r["is_key_frame"] else "sweeps"
            assert r["filename"].startswith(f"{folder}/{channel}/") and f"__{channel}__{r['timestamp']}." in r["filename"]
            assert (root / r["filename"]).is_file()
            if not r["is_key_frame"]:  # nuScenes: the sample that follows closest in time (or the last one)
                later = [s for s in samples.values() if s["timestamp"] >= r["timestamp"]]
                want = min(later, key=lambda s: s["timestamp"]) if later else max(samples.values(), key=lambda s: s["timestamp"])
                assert r["sample_token"] == want["token"]
    # One ego_pose per sample_data, at its timestamp.
    poses = {r["token"]: r for r in t["ego_pose"]}
    assert len(poses) == len(sd) == len({r["ego_pose_token"] for r in sd.values()})
    for r in sd.values():
        assert poses[r["ego_pose_token"]]["timestamp"] == r["timestamp"]
    # Annotation chains per instance; instance first/last/nbr agree.
    anns = {r["token"]: r for r in t["sample_annotation"]}
    for inst in t["instance"]:
        rows = [a for a in anns.values() if a["instance_token"] == inst["token"]]
        assert inst["nbr_annotations"] == len(rows)
        _check_chain(rows, anns)
        assert anns[inst["first_annotation_token"]]["prev"] == "" and anns[inst["last_annotation_token"]]["next"] == ""
    scene = t["scene"][0]
    assert scene["nbr_samples"] == len(samples) and samples[scene["first_sample_token"]]["prev"] == ""
