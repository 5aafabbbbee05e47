"""Orientation of a small body spinning about its real pole, seen from its Hill frame.

The one home of the Takahashi (2022) §2.1 DCM chain (notes
``takahashi_2022_autonomous_exploration.md`` §1.1 frames, §1.6 parameter sets): both the
offline parameter sets (:class:`gnc_nodes.models.small_bodies.SmallBodyParameters`) and the
node graph's scenario bodies (:func:`gnc_nodes.models.body.make_body` with the
``pole_longitude_deg`` / ``pole_latitude_deg`` keys) build their R_HB(t) here.

Passive DCMs from the J2000 ecliptic frame N::

    R_[BN] = R3(θ̇_p t + θ0) R1(π/2 − δ_p) R3(π/2 + α_p)     (row 3: the pole p̂ in N)
    R_[ON] = R3(ω + F) R1(i) R3(Ω)                          (rows: Hill x̂, ŷ, ẑ in N)
    R_HB   = R_[OB] = R_[ON] R_[BN]ᵀ,    r_Hill = R_HB r_body

with α_p, δ_p the pole's ecliptic longitude and latitude, θ̇_p the inertial spin rate about p̂,
θ0 the spin angle at t = 0 and F(t) the asteroid's true anomaly (Ω, i, ω its orbit elements).
The body's angular velocity relative to the Hill frame, in Hill components, is
ω_BH = θ̇_p p̂_H − Ḟ ẑ (Ḟ: the Hill frame's own rate about the orbit normal). SI units (rad,
rad/s, s). No ROS import.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["rotation_1", "rotation_3", "orbit_dcm", "pole_body_dcm", "PoleOrientation"]


def rotation_1(a):
    """Passive rotation R1(a) about x (3, 3)."""
    c, s = math.cos(a), math.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, s], [0.0, -s, c]])


def rotation_3(a):
    """Passive rotation R3(a) about z (3, 3)."""
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])


def orbit_dcm(ascending_node_rad, inclination_rad, argument_of_periapsis_rad, true_anomaly_rad):
    """R_[ON] = R3(ω + F) R1(i) R3(Ω): rows x̂ (Sun→asteroid), ŷ, ẑ (orbit normal) in N."""
    return (rotation_3(argument_of_periapsis_rad + true_anomaly_rad) @ rotation_1(inclination_rad)
            @ rotation_3(ascending_node_rad))


def pole_body_dcm(pole_longitude_rad, pole_latitude_rad, spin_angle_rad):
    """R_[BN] = R3(θ) R1(π/2 − δ_p) R3(π/2 + α_p) at spin angle θ = θ̇_p t + θ0; row 3 is p̂."""
    return (rotation_3(spin_angle_rad) @ rotation_1(0.5 * math.pi - pole_latitude_rad)
            @ rotation_3(0.5 * math.pi + pole_longitude_rad))


@dataclass(frozen=True)
class PoleOrientation:
    """R_HB(t) of a body spinning uniformly about an ecliptic pole, on a Kepler orbit.

    pole_longitude_rad α_p, pole_latitude_rad δ_p (J2000 ecliptic); spin_rate_rad_s θ̇_p
    (inertial, about p̂); spin_angle_at_epoch_rad θ0; the orbit's ascending_node_rad Ω,
    inclination_rad i, argument_of_periapsis_rad ω. Callable as ``(t, orbit_state) -> R_HB``,
    the rotation interface of :class:`gnc_nodes.models.harmonics.BodyFixedGravity`;
    ``orbit_state`` is a :class:`gnc_nodes.models.hill.OrbitState` at t (its true anomaly F
    and rate Ḟ).
    """

    pole_longitude_rad: float
    pole_latitude_rad: float
    spin_rate_rad_s: float
    ascending_node_rad: float
    inclination_rad: float
    argument_of_periapsis_rad: float
    spin_angle_at_epoch_rad: float = 0.0

    def spin_angle(self, t):
        """θ̇_p t + θ0 [rad]: the body's rotation about its pole since the epoch."""
        return self.spin_rate_rad_s * t + self.spin_angle_at_epoch_rad

    def orbit_dcm(self, true_anomaly_rad):
        """R_[ON] at true anomaly F [rad] (:func:`orbit_dcm`)."""
        return orbit_dcm(self.ascending_node_rad, self.inclination_rad,
                         self.argument_of_periapsis_rad, true_anomaly_rad)

    def body_dcm(self, t):
        """R_[BN] at t [s] (:func:`pole_body_dcm`)."""
        return pole_body_dcm(self.pole_longitude_rad, self.pole_latitude_rad, self.spin_angle(t))

    def hill_from_body(self, t, orbit_state):
        """R_HB = R_[ON] R_[BN]ᵀ (3, 3), r_Hill = R_HB r_body, at t [s] and the orbit state."""
        return self.orbit_dcm(orbit_state.true_anomaly_rad) @ self.body_dcm(t).T

    __call__ = hill_from_body

    def pole_in_hill(self, t, orbit_state):
        """Spin pole p̂ (3,) in Hill components."""
        return self.hill_from_body(t, orbit_state)[:, 2]

    def angular_velocity_in_hill(self, t, orbit_state):
        """ω_BH = θ̇_p p̂_H − Ḟ ẑ (3,) [rad/s]: the body's rotation relative to the Hill frame
        (dR_HB/dt = [ω_BH]× R_HB)."""
        return self.hill_from_body_and_rate(t, orbit_state)[1]

    def hill_from_body_and_rate(self, t, orbit_state):
        """(R_HB (3, 3), ω_BH (3,) [rad/s]) at t from one DCM evaluation (frame transforms)."""
        rot = self.hill_from_body(t, orbit_state)
        w = self.spin_rate_rad_s * rot[:, 2]
        w[2] -= orbit_state.anomaly_rate_rad_s
        return rot, w

    @property
    def obliquity_rad(self):
        """Angle between the pole and the orbit normal."""
        p = self.body_dcm(0.0)[2]
        h = self.orbit_dcm(0.0)[2]
        return math.acos(max(-1.0, min(1.0, float(p @ h))))
