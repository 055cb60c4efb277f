"""The parameters a stress sweep can vary: where each one acts (data or pipeline), its config key and unit.

Data-side parameters are simulator config keys: every sweep point regenerates the scenes with `simradar`.
Pipeline-side parameters are bench config keys (the radar calibration the pipeline uses, the radar-camera time
offset, the focal normalisation): the scenes are generated once and every point reads the same files.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from typedyaml import ConfigError


@dataclass(frozen=True)
class SweepParameter:
    name: str
    unit: str
    side: Literal["data", "pipeline"]
    key: str  # simradar SimConfig key path (data) or star_vlm BenchConfig key path (pipeline)
    description: str

    def override(self, value: float) -> str:
        """The `key=value` override of one sweep point."""
        if self.name == "extrinsic_translation_error_m":
            return f"{self.key}=[0.0, {value!r}, 0.0]"
        return f"{self.key}={value!r}"


PARAMETERS: dict[str, SweepParameter] = {p.name: p for p in (
    SweepParameter("radar_velocity_noise_mps", "m/s", "data", "rig.radar.velocity_noise_mps",
                   "1-sigma noise of the measured radial velocity"),
    SweepParameter("radar_azimuth_noise_deg", "deg", "data", "rig.radar.azimuth_noise_deg",
                   "1-sigma noise of the measured azimuth"),
    SweepParameter("underbody_probability", "fraction", "data", "rig.radar.underbody_probability",
                   "chance that a hidden vehicle point returns under the vehicle in front"),
    SweepParameter("ghost_probability", "fraction", "data", "rig.radar.ghost_probability",
                   "chance that a vehicle detection has a multipath ghost across a guardrail"),
    SweepParameter("traffic_density_veh_per_km_lane", "veh/km/lane", "data", "traffic.density_veh_per_km_lane",
                   "traffic density"),
    SweepParameter("extrinsic_yaw_error_deg", "deg", "pipeline", "perturbation.radar_yaw_error_deg",
                   "yaw error of the radar -> ego calibration the pipeline uses"),
    SweepParameter("extrinsic_translation_error_m", "m", "pipeline", "perturbation.radar_translation_error_m",
                   "lateral (ego y) translation error of the radar -> ego calibration the pipeline uses"),
    SweepParameter("time_offset_ms", "ms", "pipeline", "perturbation.radar_time_offset_ms",
                   "the pipeline takes each radar sweep as captured this much later than stamped"),
    SweepParameter("f_norm_px", "px", "pipeline", "image.f_norm_px",
                   "focal-length normalisation of the QA images (changes only what a model sees)"),
)}


def sweep_parameter(name: str, source: str) -> SweepParameter:
    """The registry entry of `name`; ConfigError naming `source`, the name and the valid ones."""
    if name not in PARAMETERS:
        raise ConfigError(f"{source}: unknown sweep parameter '{name}'; valid: {', '.join(PARAMETERS)}")
    return PARAMETERS[name]
