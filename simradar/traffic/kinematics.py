"""Exact states inside a highway-env Euler step, and the lift to the global frame.

highway-env integrates the kinematic bicycle model with one explicit Euler step per `dt`:
    beta  = arctan(tan(steering) / 2)                      slip angle at the body centre
    v     = speed * [cos(heading + beta), sin(heading + beta)]
    omega = speed * sin(beta) / (LENGTH / 2)
    position += v dt;  heading += omega dt;  speed += acceleration dt
so between two steps the body centre moves on a straight line at v and the heading turns at omega: the
state at any time inside step k is p_k + v_k tau, h_k + omega_k tau (tau = t - t_k), exactly.

highway-env's frame has y pointing to the right of a vehicle heading +x (screen coordinates). The global frame
is right-handed, z up: x_g = x_hw, y_g = -y_hw, yaw_g = -heading_hw, yaw rates negated.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class StepRecord:
    """The states of N vehicles at the start of one Euler step (highway-env frame), with their step inputs."""

    time_s: float  # step start, seconds after the scene start
    position_hw_m: np.ndarray  # (N, 2) body centre
    heading_hw_rad: np.ndarray  # (N,)
    speed_mps: np.ndarray  # (N,)
    steering_rad: np.ndarray  # (N,) front wheel angle used by this step
    length_m: np.ndarray  # (N,) wheelbase of the bicycle model (= LENGTH)
    acceleration_mps2: np.ndarray  # (N,) speed change rate used by this step

    @property
    def slip_rad(self) -> np.ndarray:
        return np.arctan(0.5 * np.tan(self.steering_rad))

    @property
    def velocity_hw_mps(self) -> np.ndarray:
        """(N, 2) body-centre velocity used by the step (slip-angle correct)."""
        angle = self.heading_hw_rad + self.slip_rad
        return self.speed_mps[:, None] * np.stack([np.cos(angle), np.sin(angle)], axis=-1)

    @property
    def yaw_rate_hw_radps(self) -> np.ndarray:
        return self.speed_mps * np.sin(self.slip_rad) / (self.length_m / 2)


@dataclass(frozen=True)
class PlanarState:
    """N body-centre states in the global frame (right-handed, z up), at one instant."""

    position_m: np.ndarray  # (N, 2)
    yaw_rad: np.ndarray  # (N,)
    velocity_mps: np.ndarray  # (N, 2)
    yaw_rate_radps: np.ndarray  # (N,)


def interpolate_global(record: StepRecord, tau_s: float) -> PlanarState:
    """States `tau_s` seconds after the step start (0 <= tau_s <= dt), lifted to the global frame."""
    velocity = record.velocity_hw_mps
    omega = record.yaw_rate_hw_radps
    position = record.position_hw_m + velocity * tau_s
    heading = record.heading_hw_rad + omega * tau_s
    flip = np.array([1.0, -1.0])
    return PlanarState(position * flip, -heading, velocity * flip, -omega)


def rear_axle(state: PlanarState, length_m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """((N, 2) position, (N, 2) velocity) of the rear-axle centre, LENGTH/2 behind the body centre.

    The velocity is that of a point on the rigid body: v_c + omega x r, with r = -(L/2) [cos yaw, sin yaw];
    in the bicycle model it equals speed * cos(beta) along the heading.
    """
    direction = np.stack([np.cos(state.yaw_rad), np.sin(state.yaw_rad)], axis=-1)
    r = -0.5 * np.asarray(length_m)[:, None] * direction
    w = state.yaw_rate_radps[:, None]
    velocity = state.velocity_mps + w * np.stack([-r[:, 1], r[:, 0]], axis=-1)
    return state.position_m + r, velocity
