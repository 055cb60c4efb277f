"""Lane-marking geometry: dash pattern along the arc length, width, and pieces that join exactly."""
import numpy as np
import pytest

from simradar.camera.ground import marking_quads_global
from simradar.world import LaneMarking


def test_dashes_follow_arc_length_closed_form():
    # An L-shaped polyline, 20 m east then 16 m north: dashes of 3 m every 12 m from its start.
    line = np.array([[0.0, 0.0, 0.0], [20.0, 0.0, 0.0], [20.0, 16.0, 0.0]])
    quads = marking_quads_global(LaneMarking(line, "dashed", width_m=0.2, dash_length_m=3.0, gap_length_m=9.0))
    centre = quads.mean(axis=1)[:, :2]
    # Arc length of each quad's centre: along x on the first leg, 20 + y on the second.
    arc = np.where(centre[:, 1] < 0.5, centre[:, 0], 20.0 + centre[:, 1])
    assert np.all(np.mod(arc, 12.0) < 3.0)
    painted = np.linalg.norm(quads[:, 1] - quads[:, 0], axis=1).sum()
    assert painted == pytest.approx(9.0, abs=0.15)  # dashes [0, 3], [12, 15], [24, 27]; the corner (20 m) is in a gap
    assert np.all(quads[..., 2] == 0.0)


def test_solid_line_width_and_shared_edges():
    x = np.linspace(0.0, 100.0, 3)
    line = np.stack([x, np.zeros(3), np.zeros(3)], axis=-1)
    quads = marking_quads_global(LaneMarking(line, "solid", width_m=0.15))
    assert len(quads) == 20  # cut into 5 m pieces
    np.testing.assert_allclose(np.abs(quads[..., 1]), 0.075)
    np.testing.assert_array_equal(quads[1:, 0], quads[:-1, 1])  # consecutive pieces share their edge exactly
    np.testing.assert_array_equal(quads[1:, 3], quads[:-1, 2])
    assert quads[..., 0].min() == 0.0 and quads[..., 0].max() == 100.0


def test_degenerate_marking_has_no_quads():
    assert marking_quads_global(LaneMarking(np.zeros((1, 3)), "solid")).shape == (0, 4, 3)
    assert marking_quads_global(LaneMarking(np.zeros((3, 3)), "dashed")).shape == (0, 4, 3)
