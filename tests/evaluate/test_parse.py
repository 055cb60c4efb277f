import pytest

from star_vlm.evaluate.parse import parse_answer, parse_motion, parse_velocity_mps


@pytest.mark.parametrize("text, expected", [
    ("The point has motion state moving.", "moving"),
    ("The point has motion state STATIC.", "static"),
    ("static", "static"),
    ("  Moving!", "moving"),
    ("The point has motion state static, it is not moving.", "static"),  # template wins over other words
    ("It is moving, or static.", None),  # both words, no template: ambiguous
    ("The point is immobile.", None),
    ("movingly staticky", None),  # whole words only
    ("", None),
])
def test_parse_motion(text, expected):
    assert parse_motion(text) == expected


@pytest.mark.parametrize("text, expected", [
    ("The point has radial velocity -3.25 m/s relative to the camera.", -3.25),
    ("The point has radial velocity \u22123.25 m/s relative to the camera.", -3.25),  # Unicode minus
    ("The point has radial velocity +4 m/s relative to the camera.", 4.0),
    ("velocity 0.50m/s", 0.5),
    ("The ego vehicle has velocity 12.00 M/S.", 12.0),
    ("At 20 m the point moves at -1.5 m/s.", -1.5),  # the number before m/s, not the range
    ("-7.1", -7.1),  # a bare number answer
    ("The point has radial velocity .5 m/s", 0.5),
    ("The point has radial velocity fast m/s", None),
    ("The point is static.", None),
    ("version 1.2.3 m/s", None),
])
def test_parse_velocity(text, expected):
    got = parse_velocity_mps(text)
    assert got == (pytest.approx(expected) if expected is not None else None)


def test_dispatch_by_task():
    assert parse_answer("motion", "moving") == "moving"
    assert parse_answer("ego_velocity", "The ego vehicle has velocity 3.10 m/s.") == pytest.approx(3.1)
