"""Closed-form hovering analysis (Broschart 2006, §2.3.1, §3.4.2, §4.3.4, §4.4, §5.3.1, §6.6).

Pure numpy, SI units. Frame: small-body-fixed rotating frame, +z = spin axis.
The zero-velocity-surface / Hessian analysis lives in
:mod:`gnc_nodes.models.rotating_frame`; this module only holds the scalar
closed forms used for mission sizing.
"""
import numpy as np

from gnc_nodes.models.constants import G as G_DEFAULT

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


def spin_period_for_resonance_radius(mu, radius):
    """Rotation period P = 2 pi sqrt(R_r^3 / mu) [s] whose resonance radius is ``radius`` [m]
    (Eq. 2.16 inverted; e.g. notes §6A item 3: 15x7x6 km, 2.3 g/cm^3, R_r = 23.7 km -> 10.0 h)."""
    return 2.0 * np.pi * np.sqrt(np.asarray(radius, float) ** 3 / np.asarray(mu, float))


def commensurability_radius(mu, spin_rate, n_orbits, n_rotations):
    """Radius [m] of the circular Kepler orbit making ``n_orbits`` revolutions while the body
    turns ``n_rotations`` times: R_r (n_rotations / n_orbits)^(2/3) (Kepler's third law with
    Eq. 2.16). The 3 orbits : 2 rotations resonance of §3.4.2 is n_orbits=3, n_rotations=2
    (18.1 km for R_r = 23.7 km, notes §6A item 3)."""
    return resonance_radius(mu, spin_rate) * (float(n_rotations) / float(n_orbits)) ** (2.0 / 3.0)


def point_mass_region_border(rho):
    """Border between the "-,-,-" and "+,-,-" ZVS regions of a point mass outside R_r
    (Eqs. 4.34-4.35, §4.4, Fig. 4.7).

    rho = |r| / R_r >= 1 (broadcasts). Returns (s, z), both in units of R_r, with
    s = sqrt(x^2 + y^2) the distance from the spin axis (the figure's "x" in a meridian
    plane) and z the height: s^2 = (2/3) rho^2 - (2/3) / rho, z^2 = (1/3) rho^2 + (2/3) / rho
    (so s^2 + z^2 = rho^2). "+,-,-" lies on the equator side (|z| smaller), "-,-,-" toward
    the poles; at rho = 1 the border meets the equator.
    """
    rho = np.asarray(rho, float)
    if np.any(rho < 1.0):
        raise ValueError("the region border of Eqs. 4.34-4.35 exists only for |r| >= R_r")
    s2 = (2.0 / 3.0) * rho ** 2 - (2.0 / 3.0) / rho
    z2 = (1.0 / 3.0) * rho ** 2 + (2.0 / 3.0) / rho
    return np.sqrt(s2), np.sqrt(z2)


def max_jacobi_increase_sphere_1d(mu, spin_rate, chi):
    """Delta J_+ [m^2/s^2] of a one-sided 1-D dead-band (plane x = R_c < |r0|, no open loop)
    around a point mass, for an equatorial hover point r0 = chi R_r x_hat (§4.3.4,
    Eqs. 4.27-4.31; closed form [derived] in the notes §4.6 / §6A item 9):

        Delta J_+ = (mu / R_r) (chi^2 / 2 + 1 / chi - 3/2),

    independent of R_c, since the critical points [R_c, +-sqrt(R_r^2 - R_c^2), 0] lie on
    |r| = R_r where J = -(3/2) mu / R_r. Tends to 0 (quadratically) as chi -> 1.
    sqrt(2 Delta J_+) is the largest tolerable initial velocity error (Eq. 4.31).
    """
    chi = np.asarray(chi, float)
    rr = resonance_radius(mu, spin_rate)
    return np.asarray(mu, float) / rr * (0.5 * chi ** 2 + 1.0 / chi - 1.5)


# --------------------------------------------------------------------------- plume lift-off
def plume_liftoff_altitude(thrust_acc, spacecraft_mass, density, body_radius, particle_radius,
                           half_angle, G=G_DEFAULT):
    """Altitude h [m] below which a thruster plume lifts surface particles off (Eq. 6.25, §6.6.2).

    Back-of-the-envelope model: conical plume of half angle ``half_angle`` [rad] with uniform
    pressure p = m ||T|| / (pi h^2 sin^2 psi) on the ground (Eqs. 6.21-6.22), spherical
    particles of radius ``particle_radius`` [m] of the same density ``density`` [kg/m^3] as the
    spherical body of radius ``body_radius`` [m] (Eqs. 6.23-6.24, no centrifugal term):

        h = 3 / (4 pi rho sin psi) sqrt(m ||T|| / (G R_sb r_p)).

    thrust_acc ||T|| [m/s^2] (thrust per unit spacecraft mass), spacecraft_mass m [kg].
    h grows as sqrt(||T||): the thesis prose calls it "proportional to the thrust magnitude",
    an erratum (notes §8).
    """
    g = float(G)
    return (3.0 / (4.0 * np.pi * density * np.sin(half_angle))
            * np.sqrt(spacecraft_mass * np.asarray(thrust_acc, float)
                      / (g * body_radius * particle_radius)))


def plume_hover_thrust(density, body_radius, altitude, G=G_DEFAULT):
    """Open-loop hovering thrust ||T|| = 4 pi G rho R_sb^3 / (3 (R_sb + h)^2) [m/s^2] over a
    non-rotating sphere at altitude h [m] (Eq. 6.26)."""
    g = float(G)
    dist = body_radius + np.asarray(altitude, float)
    return 4.0 * np.pi * g * density * body_radius ** 3 / (3.0 * dist ** 2)


def plume_liftoff_altitude_hovering(spacecraft_mass, density, body_radius, particle_radius,
                                    half_angle):
    """Lift-off altitude [m] of a spacecraft hovering open loop over a sphere: Eq. 6.25 with the
    thrust of Eq. 6.26 solved for h (Eq. 6.27; G cancels):

        h = -R_sb/2 + sqrt(R_sb^2/4 + 3 R_sb / (2 sin psi) sqrt(m / (3 pi rho r_p))).

    Illustrative example (notes §6A item 8): R_sb = 160 m, rho = 2000 kg/m^3, m = 500 kg,
    psi = 15 deg, r_p = 1 mm -> h = 25.7 m.
    """
    r = float(body_radius)
    return -0.5 * r + np.sqrt(0.25 * r * r + 1.5 * r / np.sin(half_angle)
                              * np.sqrt(spacecraft_mass / (3.0 * np.pi * density * particle_radius)))
