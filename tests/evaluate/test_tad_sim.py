import json
import shutil

import numpy as np
import pytest

from star_vlm.cli import main as cli_main
from star_vlm.errors import StarVLMError
from star_vlm.evaluate.tad_sim import (EgoTrack, MCQ_LETTERS, TADThresholds, classify_ego_motion, mcq_options,
                                       sample_rng, tad_records_from_dataset, yaw_from_quaternions)
from star_vlm.evaluate.tadbench import MOTION_PHRASES, read_tad, score_tad

T_S = np.linspace(0.0, 2.0, 51)  # a 2 s window sampled at 25 Hz


def track(t_s, speed_mps, heading_rad, pos_xy_m):
    """EgoTrack from ego quantities; yaw goes through quaternions and unwrapping as in the dataset reader."""
    quats = np.stack([np.cos(heading_rad / 2), 0 * t_s, 0 * t_s, np.sin(heading_rad / 2)], axis=1)
    yaw = np.unwrap(yaw_from_quaternions(quats))
    return EgoTrack(np.round(t_s * 1e6).astype(np.int64), np.asarray(speed_mps, float), yaw, pos_xy_m)


def in_global(psi0_rad, forward_m, left_m, origin=(100.0, -50.0)):
    """(N, 2) global positions of ego-frame (forward, left) offsets from a start heading psi0."""
    c, s = np.cos(psi0_rad), np.sin(psi0_rad)
    return np.stack([origin[0] + c * forward_m - s * left_m, origin[1] + s * forward_m + c * left_m], axis=1)


def straight(v_mps=20.0, psi0=0.7):
    return track(T_S, np.full_like(T_S, v_mps), np.full_like(T_S, psi0), in_global(psi0, v_mps * T_S, 0 * T_S))


def lane_change(amplitude_m, v_mps=20.0, psi0=np.pi / 2, duration_s=2.0):
    """Lateral sine profile y = A/2 (1 - cos(pi t / T)); heading atan(y'/v) is back to psi0 at t = T."""
    lateral = amplitude_m / 2 * (1 - np.cos(np.pi * T_S / duration_s))
    dlat = amplitude_m / 2 * np.pi / duration_s * np.sin(np.pi * T_S / duration_s)
    heading = psi0 + np.arctan2(dlat, v_mps)
    return track(T_S, np.hypot(v_mps, dlat), heading, in_global(psi0, v_mps * T_S, lateral))


def turn(total_rad, v_mps=10.0, psi0=3.0):
    """Constant-speed circular arc turning by total_rad over the window (crosses +-pi from psi0 = 3 rad)."""
    omega = total_rad / T_S[-1]
    radius = v_mps / abs(omega)
    side = np.sign(omega)  # centre on the left for a left turn
    rel = omega * T_S  # heading change so far
    forward, left = radius * np.sin(np.abs(rel)), side * radius * (1 - np.cos(rel))
    return track(T_S, np.full_like(T_S, v_mps), psi0 + omega * T_S, in_global(psi0, forward, left))


def braking(v0_mps, a_mps2):
    """Constant (de)celeration a from v0, clamped at standstill: v = max(v0 + a t, 0)."""
    t_stop = -v0_mps / a_mps2 if a_mps2 < 0 else np.inf
    t = np.minimum(T_S, t_stop)
    return track(T_S, np.maximum(v0_mps + a_mps2 * T_S, 0.0), np.full_like(T_S, -1.0),
                 in_global(-1.0, v0_mps * t + a_mps2 * t ** 2 / 2, 0 * T_S))


@pytest.mark.parametrize("ego, phrase", [
    (straight(), "Straight, constant speed"),
    (lane_change(3.5), "Change lane to the left"),
    (lane_change(-3.5), "Change lane to the right"),
    (lane_change(3.5, psi0=-2.5), "Change lane to the left"),
    (turn(np.pi / 2), "Turn left"),
    (turn(-np.pi / 2), "Turn right"),
    (braking(10.0, -6.0), "Stopping"),
    (braking(0.0, 2.0), "Starting"),
    (braking(0.0, 0.0), "Stopped"),
    (braking(0.2, -0.1), "Stopped"),
])
def test_closed_form_trajectories_give_their_phrase(ego, phrase):
    assert classify_ego_motion(ego).phrase == phrase


def test_features_match_closed_form():
    v = classify_ego_motion(lane_change(3.5))
    assert v.lateral_m == pytest.approx(3.5, abs=1e-9) and v.heading_change_deg == pytest.approx(0.0, abs=1e-9)
    v = classify_ego_motion(turn(-np.pi / 2))
    assert v.heading_change_deg == pytest.approx(-90.0, abs=1e-9)
    v = classify_ego_motion(braking(10.0, -6.0))
    assert (v.speed_first_mps, v.speed_last_mps) == (10.0, 0.0)


@pytest.mark.parametrize("ego, reason", [
    (braking(15.0, 2.5), "speed_change"),  # 15 -> 20 m/s: neither constant speed nor starting
    (braking(1.0, 0.0), "slow"),  # creeping at 1 m/s
    (lane_change(3.5, duration_s=4.0), "lateral"),  # first half of a slow lane change: 1.75 m, heading 3.9 deg
    (turn(np.radians(15.0)), "heading"),  # a 15 deg bend is no turn
])
def test_ambiguous_windows_are_skipped(ego, reason):
    verdict = classify_ego_motion(ego)
    assert verdict.phrase is None and verdict.reason == reason


def test_lateral_reason_and_thresholds():
    drift = track(T_S, np.full_like(T_S, 20.0), np.zeros_like(T_S), in_global(0.0, 20.0 * T_S, 0.75 * T_S))
    assert classify_ego_motion(drift).reason == "lateral"  # 1.5 m sideways, heading kept (not a lane change)
    assert classify_ego_motion(drift, TADThresholds(lane_change_lateral_m=1.2)).phrase == "Change lane to the left"
    with pytest.raises(StarVLMError, match="stopped_speed_mps"):
        TADThresholds(stopped_speed_mps=2.0)
    with pytest.raises(StarVLMError, match="turn_heading_deg"):
        TADThresholds(turn_heading_deg=-1.0)


def test_window_needs_history():
    ego = straight()
    assert ego.window(int(2e6), 3.0) is None
    window = ego.window(int(2e6), 1.0)
    assert window.timestamp_us[0] == int(1e6) and window.timestamp_us[-1] == int(2e6)


def test_mcq_options_are_seeded_and_valid():
    letters = set()
    for i in range(200):
        phrase = MOTION_PHRASES[i % len(MOTION_PHRASES)]
        options, letter = mcq_options(phrase, sample_rng(3, f"token{i}"))
        assert len(set(options)) == 4 and set(options) <= set(MOTION_PHRASES)
        assert options[MCQ_LETTERS.index(letter)] == phrase and options.count(phrase) == 1
        assert (options, letter) == mcq_options(phrase, sample_rng(3, f"token{i}"))
        letters.add(letter)
    assert letters == set(MCQ_LETTERS)


@pytest.fixture(scope="module")
def tad_out(sim_dataset, tmp_path_factory):
    out = tmp_path_factory.mktemp("tad")
    code = cli_main(["tad", str(sim_dataset), "--version", "v1.0-sim", "--out", str(out), "--window-s", "1.0",
                     "--frames", "3", "--seed", "5"])
    assert code == 0
    return out


def test_command_writes_loadable_records(tad_out, sim_dataset):
    vqa, mcq = read_tad(tad_out / "tad_vqa.jsonl"), read_tad(tad_out / "tad_mcq.jsonl")
    summary = json.loads((tad_out / "tad_summary.json").read_text())
    assert len(vqa) == len(mcq) == summary["records_per_file"] >= 1
    samples = json.loads((sim_dataset / "v1.0-sim" / "sample.json").read_text())
    assert summary["keyframes"] == len(samples) == summary["records_per_file"] + summary["skipped"]
    assert all(not r.options for r in vqa) and all(len(r.options) == 4 for r in mcq)
    rows = [json.loads(line) for line in (tad_out / "tad_mcq.jsonl").read_text().splitlines()]
    sample_data = {sd["token"]: sd for sd in json.loads((sim_dataset / "v1.0-sim" / "sample_data.json").read_text())}
    for row in rows:
        assert row["options"][MCQ_LETTERS.index(row["answer"])] == row["truth_phrase"]
        assert row["question"].endswith(" ".join(f"{k}. {o}" for k, o in zip(MCQ_LETTERS, row["options"])))
        key = sample_data[row["camera_token"]]
        assert key["sample_token"] == row["sample_token"] and key["is_key_frame"]
        assert row["images"][-1].endswith(key["filename"]) and all("CAM_FRONT" in p for p in row["images"])
        stamps = row["frame_timestamps_us"]
        assert stamps == sorted(stamps) and stamps[-1] - stamps[0] == pytest.approx(1e6, abs=1e5)


def test_truth_phrase_agrees_with_pose_differences(tad_out, sim_dataset):
    """Straight records: the ego-pose speed over the window (finite differences) is constant within 1.5 m/s."""
    tables = sim_dataset / "v1.0-sim"
    poses = {p["token"]: p for p in json.loads((tables / "ego_pose.json").read_text())}
    cams = sorted((sd["timestamp"], poses[sd["ego_pose_token"]]["translation"][:2])
                  for sd in json.loads((tables / "sample_data.json").read_text()) if sd["fileformat"] == "jpg")
    t = np.array([c[0] for c in cams]) * 1e-6
    xy = np.array([c[1] for c in cams])
    speed = np.linalg.norm(np.diff(xy, axis=0), axis=1) / np.diff(t)
    checked = 0
    for line in (tad_out / "tad_vqa.jsonl").read_text().splitlines():
        row = json.loads(line)
        if row["truth_phrase"] == "Straight, constant speed":
            end = row["frame_timestamps_us"][-1] * 1e-6
            inside = speed[(t[1:] <= end + 1e-6) & (t[:-1] >= end - 1.0 - 1e-6)]
            assert inside.size >= 5 and np.ptp(inside) < 1.5 and inside.min() > 1.5
            checked += 1
    assert checked >= 1, "the sim_dataset fixture should give at least one 'Straight, constant speed' window"


def test_score_truth_and_wrong_answers(tad_out):
    for name in ("tad_vqa.jsonl", "tad_mcq.jsonl"):
        records = read_tad(tad_out / name)
        kind = "mcq" if records[0].options else "exact_vqa"
        truth = {r.id: r.answer for r in records}
        assert score_tad(records, truth)[kind]["accuracy"] == 1.0
        first = records[0]
        if kind == "mcq":
            wrong = next(k for k in first.letters if k != first.answer)
        else:
            wrong = next(p for p in MOTION_PHRASES if p != first.answer)
        result = score_tad(records, {**truth, first.id: f"{wrong}."})[kind]
        assert result["correct"] == len(records) - 1
        dropped = score_tad(records, {k: v for k, v in truth.items() if k != first.id})[kind]
        assert dropped["correct"] == len(records) - 1 and dropped["n_missing"] == 1


def test_deterministic_output(tad_out, sim_dataset, tmp_path):
    assert cli_main(["tad", str(sim_dataset), "--out", str(tmp_path), "--window-s", "1.0", "--frames", "3",
                     "--seed", "5"]) == 0
    for name in ("tad_vqa.jsonl", "tad_mcq.jsonl", "tad_summary.json"):
        assert (tmp_path / name).read_bytes() == (tad_out / name).read_bytes()


def test_missing_truth_and_bad_arguments(sim_dataset, tmp_path):
    root = tmp_path / "no_truth"
    shutil.copytree(sim_dataset / "v1.0-sim", root / "v1.0-sim")
    shutil.copytree(sim_dataset / "maps", root / "maps")
    with pytest.raises(StarVLMError, match="ego_motion.json"):
        tad_records_from_dataset(root)
    with pytest.raises(StarVLMError, match="window_s"):
        tad_records_from_dataset(sim_dataset, window_s=0.0)


def test_score_command_scores_tad_records(tmp_path):
    from star_vlm.cli import main

    tad = tmp_path / "tad.jsonl"
    tad.write_text(json.dumps({"id": "a", "question": "q", "options": None, "answer": "Stopped", "scene_token": "s",
                               "sample_token": "t1"}) + "\n" + json.dumps(
        {"id": "b", "question": "q", "options": ["Turn left", "Stopped"], "answer": "B", "scene_token": "s",
         "sample_token": "t2"}) + "\n")
    pred = tmp_path / "pred.jsonl"
    pred.write_text(json.dumps({"id": "a", "prediction": " stopped."}) + "\n" + json.dumps({"id": "b", "prediction": "A"}) + "\n")
    assert main(["score", "--tad", str(tad), "--pred", str(pred), "--out", str(tmp_path / "out")]) == 0
    metrics = json.loads((tmp_path / "out" / "tad_metrics.json").read_text())
    assert metrics["exact_vqa"]["accuracy"] == 1.0 and metrics["mcq"]["accuracy"] == 0.0
    bad = tmp_path / "bad.jsonl"
    bad.write_text(json.dumps({"id": "zzz", "prediction": "A"}) + "\n")
    assert main(["score", "--tad", str(tad), "--pred", str(bad), "--out", str(tmp_path / "out2")]) == 2
