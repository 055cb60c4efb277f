"""The paper's exact strings."""
import pytest

from star_vlm.errors import StarVLMError
from star_vlm.qa.templates import answer, question, round_velocity


def test_paper_questions_exact():
    assert question("radial_velocity", (412, 233)) == (
        "What is the radial velocity (in m/s) of the point indicated by the red arrow at pixel (412, 233) "
        "relative to the camera?")
    assert question("motion", (7, 9)) == (
        "What is the motion state of the point indicated by the red arrow at pixel (7, 9) relative to the camera?")


def test_pixel_reference_modes():
    assert question("motion", (1, 2), "arrow") == (
        "What is the motion state of the point indicated by the red arrow relative to the camera?")
    assert question("radial_velocity", (1, 2), "coords") == (
        "What is the radial velocity (in m/s) of the point at pixel (1, 2) relative to the camera?")


def test_paper_answers_exact():
    assert answer("motion", "moving") == "The point has motion state moving."
    assert answer("motion", "static") == "The point has motion state static."
    assert answer("radial_velocity", -3.14159) == "The point has radial velocity -3.14 m/s relative to the camera."
    assert answer("radial_velocity", 2.0) == "The point has radial velocity 2.00 m/s relative to the camera."
    assert answer("ego_velocity", 12.346) == "The ego vehicle has velocity 12.35 m/s."
    assert question("ego_velocity", None) == "What is the velocity (in m/s) of the ego vehicle (camera) in the last frame?"


def test_no_negative_zero():
    assert round_velocity(-0.004) == 0.0
    assert answer("radial_velocity", -0.004) == "The point has radial velocity 0.00 m/s relative to the camera."


def test_bad_motion_word():
    with pytest.raises(StarVLMError, match="motion label"):
        answer("motion", "parked")
