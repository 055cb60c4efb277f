"""The paper's exact question and answer strings (section "Prompt Design"), and the ego-velocity pair in their style.

Pixel reference modes change only the question: `arrow_and_coords` (paper), `arrow`, `coords`.
Velocities are written with two decimals; -0.00 is written 0.00.
"""
from __future__ import annotations

from star_vlm.errors import StarVLMError

_SUBJECT = {
    "arrow_and_coords": "the point indicated by the red arrow at pixel ({x}, {y})",
    "arrow": "the point indicated by the red arrow",
    "coords": "the point at pixel ({x}, {y})",
}
_QUESTION = {
    "radial_velocity": "What is the radial velocity (in m/s) of {subject} relative to the camera?",
    "motion": "What is the motion state of {subject} relative to the camera?",
}
EGO_QUESTION = "What is the velocity (in m/s) of the ego vehicle (camera) in the last frame?"
MOTION_WORDS = ("moving", "static")


def round_velocity(value_mps: float) -> float:
    """Velocity as the answer writes it: two decimals, no negative zero."""
    rounded = round(float(value_mps), 2)
    return 0.0 if rounded == 0 else rounded


def question(task: str, pixel: tuple[int, int] | None, pixel_reference: str = "arrow_and_coords") -> str:
    if task == "ego_velocity":
        return EGO_QUESTION
    if task not in _QUESTION or pixel_reference not in _SUBJECT:
        raise StarVLMError(f"no question template for task '{task}' / pixel_reference '{pixel_reference}'")
    x, y = pixel
    return _QUESTION[task].format(subject=_SUBJECT[pixel_reference].format(x=int(x), y=int(y)))


def answer(task: str, label: str | float) -> str:
    if task == "motion":
        if label not in MOTION_WORDS:
            raise StarVLMError(f"motion label must be one of {MOTION_WORDS}, got {label!r}")
        return f"The point has motion state {label}."
    if task == "radial_velocity":
        return f"The point has radial velocity {round_velocity(label):.2f} m/s relative to the camera."
    if task == "ego_velocity":
        return f"The ego vehicle has velocity {round_velocity(label):.2f} m/s."
    raise StarVLMError(f"no answer template for task '{task}'")
