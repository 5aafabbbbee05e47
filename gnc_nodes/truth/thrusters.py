"""Thrust execution with errors: what the actuators really do with a command.

Errors per commanded arc (the open-loop acceleration of a frame counts as one arc):
magnitude scale 1 + N(0, magnitude_sigma), a pointing error of N(0, pointing_sigma_rad)
about a uniformly random axis perpendicular to the command, and for burns N(0, timing_sigma_s)
on the start time and on the duration (Broschart 2006 §4.11 uses 1 % open-loop magnitude
errors and 1 ms burn-time errors).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gnc_nodes.models.thrust import Burn


@dataclass(frozen=True)
class ExecutionErrors:
    magnitude_sigma: float = 0.0    # relative 1-sigma
    pointing_sigma_rad: float = 0.0
    timing_sigma_s: float = 0.0


def perturb_vector(vec: np.ndarray, errors: ExecutionErrors, rng: np.random.Generator) -> np.ndarray:
    """Apply magnitude and pointing errors to one commanded acceleration vector."""
    norm = float(np.linalg.norm(vec))
    scale = 1.0 + errors.magnitude_sigma * rng.standard_normal()
    angle = errors.pointing_sigma_rad * rng.standard_normal()
    phi = rng.uniform(0.0, 2.0 * np.pi)
    if norm == 0.0:
        return np.zeros(3)
    u = vec / norm
    helper = np.array([1.0, 0.0, 0.0]) if abs(u[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    e1 = np.cross(u, helper)
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(u, e1)
    axis = np.cos(phi) * e1 + np.sin(phi) * e2
    # Rodrigues rotation of u about an axis perpendicular to it
    rotated = u * np.cos(angle) + np.cross(axis, u) * np.sin(angle)
    return norm * scale * rotated


def execute(open_loop: np.ndarray, burns: list[Burn], t_start: float, t_end: float,
            errors: ExecutionErrors, rng: np.random.Generator) -> tuple[np.ndarray, list[Burn]]:
    """Actual open-loop acceleration and burns, clipped to [t_start, t_end].

    The ΔV of what was executed is ``ThrustSchedule(open_loop, burns).delta_v(t_start, t_end)``
    (:mod:`gnc_nodes.models.thrust`).

    Random draws are made for every command in order, whether or not it is clipped away,
    so the random stream does not depend on the frame boundaries of later commands.
    """
    actual_ol = perturb_vector(np.asarray(open_loop, float), errors, rng)
    actual = []
    for burn in burns:
        acc = perturb_vector(np.asarray(burn.acc, float), errors, rng)
        start = burn.start_s + errors.timing_sigma_s * rng.standard_normal()
        duration = max(0.0, burn.duration_s + errors.timing_sigma_s * rng.standard_normal())
        start_c, end_c = max(start, t_start), min(start + duration, t_end)
        if end_c > start_c:
            actual.append(Burn(start_c, end_c - start_c, acc))
    return actual_ol, actual
