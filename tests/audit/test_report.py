"""Audit aggregation on hand-built keyframes with known answers (no dataset needed)."""
import math

import numpy as np
import pytest

from star_vlm.audit.collect import AnnoRows, AuditData, FilterVerdicts, RadarPoints
from star_vlm.audit.projection_error import TruePixels, carry_with_bodies
from star_vlm.audit.report import filter_metrics, filter_sweep, projection_metrics, radar_label_metrics
from star_vlm.config import BenchConfig


def keyframe(uv, depth, visible, kind, label_v, truth_v, label_motion, moving, kept=None, refers=None, owner=None):
    n = len(depth)
    uv = np.asarray(uv, float)
    zeros = np.zeros((n, 2))
    return RadarPoints(
        keyframe=np.zeros(n, np.int64) if owner is None else np.asarray(owner, np.int64),
        uv_px=uv, depth_m=np.asarray(depth, float), range_m=np.asarray(depth, float),
        kept=np.ones(n, bool) if kept is None else np.asarray(kept),
        label_radial_velocity_mps=np.asarray(label_v, float), label_motion=np.asarray(label_motion, np.int8),
        truth_radial_velocity_mps=np.asarray(truth_v, float), truth_moving=np.asarray(moving, bool),
        truth_visible=np.asarray(visible, bool), truth_kind=np.asarray(kind, np.uint8),
        truth_refers_to_keyframe=np.ones(n, bool) if refers is None else np.asarray(refers, bool),
        pixels=TruePixels(uv + [3.0, 4.0], zeros + uv + [3.0, 4.0], zeros + uv + [3.0, 4.0], np.ones(n, bool),
                          np.zeros(n, bool)),
    )


def data(k, verdicts=None):
    empty = np.zeros(0)
    anno = AnnoRows(empty, empty, empty, np.zeros(0, np.int8), np.zeros(0, bool), empty)
    verdicts = verdicts or {}
    return AuditData(k, anno, empty, empty, [], 0, FilterVerdicts(verdicts, {n: 0.0 for n in verdicts}, 0), 1)


def test_sweep_runs_the_pipeline_filter_on_known_geometry():
    # A near point (10 m) and a far one (15 m) 10 px apart: at N >= 10 px the far one is occluded (tau < 5 m).
    # A third point alone 200 px away is always kept. Truth: the far one is hidden.
    k = keyframe([[100, 100], [110, 100], [400, 100]], [10.0, 15.0, 20.0], [True, False, True], [0, 4, 1],
                 [0, 0, 0], [0, 0, 0], [1, 1, 0], [True, True, False])
    rows = {(r["radius_px"], r["depth_margin_m"]): r for r in filter_sweep(k, "nearest", (5.0, 30.0), (0.3, 6.0))}
    assert rows[(30.0, 0.3)]["precision"] == 1.0 and rows[(30.0, 0.3)]["recall"] == 1.0
    assert rows[(30.0, 0.3)]["kept_count"] == 2.0
    assert rows[(5.0, 0.3)]["precision"] == pytest.approx(2 / 3)  # N too small: the far point survives
    assert rows[(30.0, 6.0)]["precision"] == pytest.approx(2 / 3)  # tau above the 5 m gap: survives
    assert rows[(30.0, 6.0)]["f1"] == pytest.approx(0.8)  # P 2/3, R 1


def test_filter_metrics_kinds_and_paper_point():
    kept = [True, False, True]
    k = keyframe([[100, 100], [110, 100], [400, 100]], [10.0, 15.0, 20.0], [True, True, False], [0, 4, 3],
                 [0, 0, 0], [0, 0, 0], [1, 1, 0], [True, True, False], kept=kept)
    cfg = BenchConfig()
    sweep = filter_sweep(k, "nearest", (30.0,), (0.3,))
    m = filter_metrics(data(k, {"none": np.ones(3, bool)}), cfg, sweep)
    assert m["filter.configured.precision"] == pytest.approx(1 / 2)  # kept: vehicle (visible), ghost (not)
    assert m["filter.configured.recall"] == pytest.approx(1 / 2)  # visible: vehicle (kept), under-body (removed)
    assert m["filter.none.precision"] == pytest.approx(2 / 3) and m["filter.none.recall"] == 1.0
    assert m["filter.kind.underbody.survival_fraction"] == 0.0
    assert m["filter.kind.ghost.survival_fraction"] == 1.0
    assert math.isnan(m["filter.kind.clutter.survival_fraction"])  # no clutter point: no rate


def test_points_of_other_cameras_are_not_scored():
    k = keyframe([[100, 100], [110, 100]], [10.0, 15.0], [True, True], [0, 0], [0, 0], [0, 0], [1, 1],
                 [True, True], refers=[True, False])
    m = filter_metrics(data(k), BenchConfig(), filter_sweep(k, "nearest", (30.0,), (0.3,)))
    assert m["filter.scored_points_count"] == 1.0 and m["filter.points_other_camera_count"] == 1.0


def test_radar_label_metrics_and_oracle_floor():
    # labels - truth: +0.5, -0.25, +1.0 (kept), the fourth point removed by the filter is ignored.
    k = keyframe([[0, 0]] * 4, [10.0] * 4, [True] * 4, [0, 0, 1, 0], [1.5, -1.25, 1.0, 9.0], [1.0, -1.0, 0.0, 0.0],
                 [1, 0, -1, 1], [True, True, False, False], kept=[True, True, True, False])
    m = radar_label_metrics(data(k))
    assert m["radar_labels.radial_velocity_mae_mps"] == pytest.approx((0.5 + 0.25 + 1.0) / 3)
    assert m["radar_labels.radial_velocity_bias_mps"] == pytest.approx((0.5 - 0.25 + 1.0) / 3)
    assert m["radar_labels.oracle_floor_mae_mps"] == pytest.approx((0.5 + 0.25 + 1.0) / 3)
    assert m["radar_labels.motion.count"] == 2.0 and m["radar_labels.motion.unknown_label_count"] == 1.0
    assert m["radar_labels.motion.accuracy"] == 0.5  # moving->moving right, moving->static wrong
    assert m["radar_labels.motion.confusion.truth_moving.label_static_count"] == 1.0
    assert m["radar_labels.motion.confusion.truth_moving.label_moving_count"] == 1.0


def test_projection_metrics_exclude_ghosts():
    k = keyframe([[0, 0], [10, 10]], [10.0, 10.0], [True, False], [0, 3], [0, 0], [0, 0], [1, 0], [True, False])
    m, errors = projection_metrics(data(k))
    assert m["projection.error_count"] == 1.0
    assert m["projection.error_px_median"] == pytest.approx(5.0)  # (3, 4) px offset


def test_carry_with_bodies_closed_form():
    # A body at (10, 0, 0) m/s turning at 0.5 rad/s ends centred at the origin after 0.1 s; the point started at the
    # end-time origin, 1 m ahead of the start-time centre (-1, 0, 0): it ends at Rz(0.05) (1, 0, 0).
    p = carry_with_bodies(np.zeros((1, 3)), np.zeros((1, 3)), np.array([[10.0, 0, 0]]), np.array([0.5]), 0.1)
    assert p[0] == pytest.approx([math.cos(0.05), math.sin(0.05), 0.0])


def test_sweep_never_takes_a_neighbour_from_another_keyframe():
    # the far point's occluder sits in another keyframe: kept at every (N, tau)
    k = keyframe([[100, 100], [110, 100]], [10.0, 15.0], [True, True], [0, 1], [0, 0], [0, 0], [1, 1],
                 [True, True], owner=[0, 1])
    rows = filter_sweep(k, "nearest", (30.0,), (0.3,))
    assert rows[0]["kept_count"] == 2.0 and rows[0]["recall"] == 1.0


def test_every_scored_filter_gets_scores_range_bins_and_qa_share():
    # 4 points at 10, 30, 50, 90 m; visible: yes, yes, no, yes. Filter "a" keeps the first three.
    k = keyframe([[0, 0]] * 4, [10.0, 30.0, 50.0, 90.0], [True, True, False, True], [0, 1, 3, 1],
                 [1.0, 2.0, 7.0, 0.0], [1.0, 1.5, 0.0, 0.0], [1, -1, 1, 0], [True, False, False, False])
    kept_a = np.array([True, True, True, False])
    m = filter_metrics(data(k, {"a": kept_a}), BenchConfig(), [])
    assert m["filter.a.precision"] == pytest.approx(2 / 3) and m["filter.a.recall"] == pytest.approx(2 / 3)
    assert m["filter.a.range.40_60m.precision"] == 0.0 and m["filter.a.range.80m_up.recall"] == 0.0
    assert m["filter.a.range.0_20m.count"] == 1.0
    # records: point 1: 2 (radial velocity + motion), point 2: 1 (motion unknown), point 3: 2 -> hidden 2 of 5
    assert m["filter.a.qa_records_not_visible_fraction"] == pytest.approx(2 / 5)
    assert m["filter.a.radial_velocity_mae_mps"] == pytest.approx((0.0 + 0.5 + 7.0) / 3)
    assert m["filter.oracle.precision"] == 1.0 and m["filter.oracle.radial_velocity_mae_mps"] == pytest.approx(0.5 / 3)
    assert m["filter.a.kind.ghost.survival_fraction"] == 1.0 and m["filter.a.kind.scenery.survival_fraction"] == 0.5
