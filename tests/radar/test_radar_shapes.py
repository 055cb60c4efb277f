"""What the scatterers take from the boxes' shapes: the footprint (geometry.box_footprint) against box_corners, and the
scene's cached scenery shapes against the shapes of the boxes the sweep keeps."""
import numpy as np
from radar_scenes import boxes, highway_scene

from simradar.radar import model, scatterers


def test_footprint_is_the_box_corners_bottom_face_bit_for_bit():
    rng = np.random.default_rng(4)
    rows = [dict(id=f"b{i}", center=tuple(rng.uniform(-500, 500, 2)) + (rng.uniform(0, 3),),
                 size=tuple(rng.uniform(0.05, 15.0, 3)), yaw=rng.uniform(-7, 7)) for i in range(500)]
    b = boxes(rows)
    corners = b.footprint_global_m
    assert corners.tobytes() == np.ascontiguousarray(b.corners_global_m[:, 4:8, :2]).tobytes()


def test_cached_scenery_shapes_match_the_shapes_of_the_kept_boxes():
    snap = highway_scene(np.random.default_rng(1))
    shape, building, rough = model._scenery_constants(snap.scenery)
    assert model._scenery_constants(snap.scenery)[0] is shape  # computed once per scenery object
    keep = np.flatnonzero(np.random.default_rng(2).random(len(snap.scenery)) < 0.5)
    fresh = scatterers.box_shape(snap.scenery.take(keep))
    for field in scatterers.BoxShape.__dataclass_fields__:
        np.testing.assert_array_equal(getattr(shape.take(keep), field), getattr(fresh, field))
    assert shape.linear.any() and not shape.linear.all()  # guardrails are line targets, posts and signs are not
    assert not building.any() and not rough.any()  # no facades or kerbs on this highway
