"""Closed-form hovering analysis (Broschart 2006, §2.3.1, §5.3.1, §6.6).

Pure numpy, SI units. Frame: small-body-fixed rotating frame, +z = spin axis.
The zero-velocity-surface / Hessian analysis lives in
:mod:`gnc_nodes.models.rotating_frame`; this module only holds the scalar
closed forms used for mission sizing.
"""
import numpy as np

SECONDS_PER_DAY = 86400.0


def resonance_radius(mu, spin_rate):
    """Resonance radius R_r = (mu / omega^2)^(1/3) [m] (Eq. 2.16).

    mu [m^3/s^2] (any length unit L gives R_r in L if mu is in L^3/s^2),
    spin_rate omega [rad/s]. Broadcasts.
    """
    return np.cbrt(np.asarray(mu, float) / np.asarray(spin_rate, float) ** 2)


def hover_cost_scale(mu, spin_rate):
    """Daily hovering cost scale Pi = 86400 s * mu / R_r^2 [m/s per day] (§5.3.1, Eq. 5.38).

    Equals the ideal daily Delta-V of inertial hovering at the resonance radius.
    """
    rr = resonance_radius(mu, spin_rate)
    return SECONDS_PER_DAY * np.asarray(mu, float) / rr ** 2


def position_coefficient(chi, lat):
    """P(chi, phi) = sqrt|1 + (chi^6 - 2 chi^3) cos^2 phi| (Eq. 5.38).

    chi = |r| / R_r [-], lat = body-fixed latitude phi [rad]. Broadcasts.
    P = 1 for every latitude at chi = 2^(1/3); P(1, 0) = 0 (equatorial
    synchronous orbit needs no thrust).
    """
    chi = np.asarray(chi, float)
    c2 = np.cos(np.asarray(lat, float)) ** 2
    return np.sqrt(np.abs(1.0 + (chi ** 6 - 2.0 * chi ** 3) * c2))


def ideal_delta_v_per_day(mu, spin_rate, r, inertial=False):
    """Ideal daily hovering Delta-V = chi^-2 P(chi, phi) Pi [m/s/day] (Eq. 5.37-5.38).

    Point-mass body, full open-loop cancellation of the nominal acceleration
    (gravity + centrifugal), i.e. 86400 s * ||a0||.
    r: body-fixed position [m], (3,) or (N, 3). inertial=True gives the
    inertial-hovering cost (gravity only, P = 1, §5.3.1).
    """
    r = np.asarray(r, float)
    rn = np.linalg.norm(r, axis=-1)
    chi = rn / resonance_radius(mu, spin_rate)
    if inertial:
        p = np.ones_like(chi)
    else:
        p = position_coefficient(chi, np.arcsin(r[..., 2] / rn))
    return p * hover_cost_scale(mu, spin_rate) / chi ** 2


def overshoot_fraction(k):
    """Dead-band overshoot ratio d / gamma = 1 / (k - 1) for T_m = k ||a0|| (Eq. 6.20).

    Distance travelled beyond the dead-band boundary while a thrust of k times
    the uncancelled acceleration cancels the velocity gained across the band.
    """
    k = np.asarray(k, float)
    if np.any(k <= 1.0):
        raise ValueError("thrust ratio k must exceed 1")
    return 1.0 / (k - 1.0)
