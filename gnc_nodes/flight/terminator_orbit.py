"""Onboard design of a frozen terminator-orbit insertion (Takahashi 2022 Ch. 3, §3.1.3, §3.3).

Notes: ``takahashi_2022_autonomous_exploration.md`` §4.3 (frozen terminator orbits), §5.1 A2/A3,
§5.3, §8. Frame: the asteroid Hill frame of :mod:`gnc_nodes.models.hill` (x̂ from the Sun to
the asteroid, the Sun along −x̂, ẑ the asteroid's orbit normal). SI units (m, s, rad).

Inputs are what the spacecraft knows onboard: the SRP acceleration magnitude a_SRP [m/s²] at
the present Sun distance (from the estimated C_SRP), the asteroid GM μ [m³/s²] (estimated) and
the Hill frame's rotation rate Ḟ [rad/s] (the asteroid's true-anomaly rate, from its
ephemeris). The design is closed form (no iteration); :func:`refine_periodic_orbit` (a
differential corrector), :func:`averaged_element_rates` (numerical orbit averaging) and
:func:`osculating_elements` serve the analyses and tests.

Design chain (Algorithm 2, "initial condition with effective SMA", the best performer of
§3.3.4, and the one the end-to-end runs fly, §6.2.3):

1. effective SMA a' = a (1 + a⁴ a_SRP²/μ²)^{3/2}                                  (3.68)
2. SRP strength angle tan Λ' = (3/2) a_SRP √(a'/μ) / Ḟ                              (3.15)
3. frozen eccentricity e = cos Λ'; ĥ = ±x̂, ê = ŷ × ĥ                          (3.16–3.18)
4. (R', v') from the elements at periapsis (f = 0) or apoapsis (f = π), SMA a'
5. R = R' (1 + a⁴ a_SRP²/μ²)^{−3/2}
6. optimal offset x0* (3.56) with the geometric a; r = R + x0* x̂, v = v'

Eq. (3.15) is printed as tan Λ = [3(1+ρ)P0(1AU)²/(2B)] √(a/(μ μ_Sun A(1−E²))); with
a_SRP = (1+ρ)P0/B (1AU/d)² and Ḟ = √(μ_Sun A(1−E²))/d² this is exactly (3/2) a_SRP √(a/μ)/Ḟ
at any point d of the asteroid's orbit (§3.1.3: "Ḟ and a_SRP are both ∝ 1/d²"), the
form used here because it takes the onboard estimate of a_SRP directly.

Velocity convention (not stated in the thesis): the orbital elements are osculating elements
of the asteroid-centred non-rotating frame instantaneously aligned with the Hill frame (§3.1.2
derives the averaged equations there and moves to the rotating frame by the transport
theorem), so the Hill-frame (rotating) velocity is v_rot = v − Ḟ ẑ × r. At periapsis and
apoapsis of a terminator orbit r lies near the ẑ axis and the correction is only Ḟ x0.

J2/J3 (§3.2, optional ``zonal=ZonalField(...)``): the linearised frozen-orbit shift
(δe', δθ) of Eqs. (3.30)–(3.42) in the (e', θ) parameterisation ĥ = [−sin θ, 0, cos θ],
ê₊ = ŷ × ĥ = [cos θ, 0, sin θ], e = e' ê₊ (the notes' convention, §4.3). b2 (3.31) and the
partials a11…a22 (3.37)–(3.40) are as printed (checked against a numerical average of the
Gauss equations, :func:`averaged_element_rates`, in the tests), but **Eqs. (3.41)–(3.42) as
printed have the wrong sign**: the solution of A·δ = −b with b1 = 0 is
δe' = +a12 b2/det, δθ = −a11 b2/det (det = a11 a22 − a12 a21). The printed signs double
the residual rate instead of cancelling it and contradict the thesis's own Fig. 3.3 remark
that e' of the θ ≈ 90° family decreases (and turns negative) for small a. Not listed in the
notes' §8 errata. :func:`zonal_gravity` builds the J2 + J3 acceleration term from the
spherical-harmonic field of :mod:`gnc_nodes.models.harmonics`.

Sign convention (§3.1.3, Algorithm 2 line 4): ĥ = −x̂ (angular momentum pointing at the Sun,
θ = 90°) gives ê = +ẑ; ĥ = +x̂ gives ê = −ẑ. The orbit centre is pushed away from the Sun:
x0 > 0.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import root

from gnc_nodes.models.harmonics import BodyFixedGravity, SphericalHarmonicGravity, fixed_rotation
from gnc_nodes.models.hill import AU_M, solve_kepler
from gnc_nodes.models.small_bodies import MU_SUN_IAU_M3S2
from gnc_nodes.models.srp import SOLAR_PRESSURE_1AU_TAKAHASHI_N_M2, cannonball_acceleration_1au

__all__ = [
    "SOLAR_PRESSURE_1AU_TAKAHASHI_N_M2", "MU_SUN_IAU_M3S2", "AU_M",
    "srp_acceleration", "srp_strength_angle", "equilibrium_offset", "optimal_offset",
    "offset_eccentricity_bias", "effective_sma_scale", "effective_semi_major_axis",
    "TerminatorOrbitDesign", "design_terminator_orbit", "design_insertion_at",
    "state_from_elements",
    "classical_elements", "osculating_elements", "propagate_samples",
    "refine_periodic_orbit", "METHODS", "ZonalField", "zonal_gravity",
    "zonal_frozen_correction", "averaged_element_rates",
]

#: Initial-condition methods, the four cases of §3.3.4 (Fig. 3.11):
#: "none" case 1 (no offset, e = cos Λ); "offset" case 2 (x0*, e = cos Λ);
#: "algorithm1" case 3 (x0*, e = cos Λ − ē_p); "algorithm2" case 4 (effective SMA).
METHODS = ("none", "offset", "algorithm1", "algorithm2")


# ----------------------------------------------------------------------------- scalar formulas
def srp_acceleration(mass_to_area_kg_m2, sun_distance_m, reflectivity=0.4,
                     pressure_1au_n_m2=SOLAR_PRESSURE_1AU_TAKAHASHI_N_M2, au_m=AU_M):
    """Far-field cannonball SRP magnitude P0(1+ρ)/B (1AU/d)² [m/s²] (Takahashi Eq. 2.9).

    Tab. 3.1 (B = 62 kg/m², ρ = 0.4, d = 1.126 AU) gives 8.12e-8 m/s² (notes §1.4).
    """
    return (cannonball_acceleration_1au(mass_to_area_kg_m2, reflectivity, pressure_1au_n_m2)
            * (au_m / sun_distance_m) ** 2)


def srp_strength_angle(a_m, mu_m3s2, srp_accel_m_s2, frame_rate_rad_s):
    """Λ [rad] from tan Λ = (3/2) a_SRP √(a/μ) / Ḟ (Eq. 3.15, rewritten; see the module doc).

    a_m: orbit SMA [m]; Λ → 0 for weak SRP, → π/2 for strong SRP.
    """
    return math.atan(1.5 * srp_accel_m_s2 * math.sqrt(a_m / mu_m3s2) / frame_rate_rad_s)


def equilibrium_offset(a_m, mu_m3s2, srp_accel_m_s2):
    """x = a³ a_SRP / μ [m]: offset of the non-rotating circular terminator orbit (3.57, 3.71)."""
    return a_m**3 * srp_accel_m_s2 / mu_m3s2


def optimal_offset(a_m, eccentricity, mu_m3s2, srp_accel_m_s2, at_apoapsis=False):
    """x0* [m] (Eq. 3.56): the offset that zeroes the mean short-period term of H.

    (a³a_SRP/μ)(1 − e)(1 + e/4) for an initial eccentric anomaly E0 = 0 (start at
    periapsis), (a³a_SRP/μ)(1 + e)(1 − e/4) for E0 = π (start at apoapsis).
    """
    e = float(eccentricity)
    factor = (1.0 + e) * (1.0 - e / 4.0) if at_apoapsis else (1.0 - e) * (1.0 + e / 4.0)
    return equilibrium_offset(a_m, mu_m3s2, srp_accel_m_s2) * factor


def offset_eccentricity_bias(offset_m, a_m, eccentricity, at_apoapsis=False):
    """ē_p, the mean short-period eccentricity from the second-order offset (Eq. 3.65).

    ē_p = −(x0²/2a²) [1 − √(1−e²) − e(2 − e + √(1−e²))] / D with D = e(1−e)²√(1−e²) for
    E0 = 0 and D = e(−1+e)(1+e)² for E0 = π (0 < e < 1). Algorithm 1 starts at e − ē_p.
    """
    e = float(eccentricity)
    s = math.sqrt(1.0 - e * e)
    num = 1.0 - s - e * (2.0 - e + s)
    den = e * (-1.0 + e) * (1.0 + e) ** 2 if at_apoapsis else e * (1.0 - e) ** 2 * s
    return -(offset_m**2 / (2.0 * a_m**2)) * num / den


def effective_sma_scale(a_m, mu_m3s2, srp_accel_m_s2):
    """(1 + a⁴a_SRP²/μ²)^{3/2}, the geometric → effective SMA factor of Eqs. (3.67)–(3.68)."""
    return (1.0 + (a_m**2 * srp_accel_m_s2 / mu_m3s2) ** 2) ** 1.5


def effective_semi_major_axis(a_m, mu_m3s2, srp_accel_m_s2):
    """a' = a (1 + a⁴a_SRP²/μ²)^{3/2} [m] (Eq. 3.68, Algorithm 2 line 1)."""
    return a_m * effective_sma_scale(a_m, mu_m3s2, srp_accel_m_s2)


# ----------------------------------------------------------------------------- J2 / J3
@dataclass(frozen=True)
class ZonalField:
    """Zonal degree-2/3 field of Tab. 3.1 form: reference_radius_m R0 [m], unnormalised c20 and
    c30 (Bennu-like: 246 m, −3.9156e-2, 1.4843e-2) and pole_sign σ_p (p̂ = σ_p ẑ, Eq. 3.26;
    −1 for the 180° obliquity of Tab. 3.1)."""

    reference_radius_m: float
    c20: float
    c30: float
    pole_sign: int = -1


def zonal_gravity(mu_m3s2, field):
    """J2 + J3 acceleration term of Eqs. (3.3)-(3.4) (perturbation only, no point mass) with
    the pole p̂ = σ_p ẑ fixed in the Hill frame: the body's spin is averaged out (fast rotator,
    §3.1.1), so only the pole direction matters. The field itself is the zonal case of
    :class:`gnc_nodes.models.harmonics.SphericalHarmonicGravity`."""
    sign = float(np.sign(field.pole_sign))
    gravity = SphericalHarmonicGravity.zonal(mu_m3s2, field.reference_radius_m,
                                             {2: field.c20, 3: field.c30})
    return BodyFixedGravity(gravity, fixed_rotation(np.diag([1.0, sign, sign])))


def zonal_frozen_correction(a_m, mu_m3s2, srp_accel_m_s2, frame_rate_rad_s, field, sun_pointing=True):
    """First-order frozen-orbit shift (δe', δθ [rad]) for J2 + J3, Eqs. (3.30)–(3.42).

    a_m: SMA of the elements [m]; n = √(μ/a³) is the spacecraft mean motion, Ḟ the frame rate;
    σ_θ* = +1 for ĥ toward the Sun (θ* = 90°), −1 away (θ* = 270°). Signs of (3.41)–(3.42)
    corrected (module docstring): δe' = a12 b2/det, δθ = −a11 b2/det.
    """
    lam = srp_strength_angle(a_m, mu_m3s2, srp_accel_m_s2, frame_rate_rad_s)
    s, c = math.sin(lam), math.cos(lam)
    n = math.sqrt(mu_m3s2 / a_m**3)
    r0, c20, c30 = field.reference_radius_m, field.c20, field.c30
    sg = float(np.sign(field.pole_sign)) * (1.0 if sun_pointing else -1.0)  # σ_p σ_θ*
    s_theta = 1.0 if sun_pointing else -1.0
    j2, j3 = 3.0 * n * r0**2 * c20 / a_m**2, 3.0 * n * r0**3 * c30 / a_m**3
    b2 = j2 * c / (4.0 * s**4) + j3 * sg * (1.0 + 4.0 * c * c) / (8.0 * s**6)        # (3.31)
    a11 = -frame_rate_rad_s * s_theta / (s * c)                                       # (3.37)
    a12 = j2 / (2.0 * s**3) + 11.0 * j3 * c * sg / (8.0 * s**5)                       # (3.38)
    a21 = j2 * (4.0 - 3.0 * s * s) / (4.0 * s**6) + j3 * (15.0 - 8.0 * s * s) * c * sg / (4.0 * s**8)  # (3.39)
    a22 = s_theta * frame_rate_rad_s / c                                              # (3.40)
    det = a11 * a22 - a12 * a21
    # Solution of [a11 a12; a21 a22] δ = −[0; b2]; (3.41)-(3.42) print the opposite sign.
    return a12 * b2 / det, -a11 * b2 / det


def averaged_element_rates(a_m, h_vec, e_vec, mu_m3s2, perturbing_accel, frame_rate_rad_s, samples=720):
    """Orbit-averaged Milankovitch rates (ḣ, ė) [1/s] in the rotating Hill frame, numerically.

    Gauss form: Ḣ = r × P, ė = (P × H + v × (r × P))/μ averaged over the mean anomaly of the
    osculating two-body orbit (a_m, h_vec, e_vec), h = H/√(μa), plus the frame terms −Ḟẑ×h and
    −Ḟẑ×e (§3.1.2). perturbing_accel maps (k, 3) positions to (k, 3) accelerations [m/s²].
    An independent check of the averaged LPEs (3.13)–(3.25) and of (3.31), (3.37)–(3.40).
    """
    h_vec, e_vec = np.asarray(h_vec, float), np.asarray(e_vec, float)
    e = float(np.linalg.norm(e_vec))
    pos, vel = [], []
    for mean_anomaly in (np.arange(samples) + 0.5) * 2.0 * math.pi / samples:
        ecc_anomaly = solve_kepler(mean_anomaly, e)
        f = 2.0 * math.atan2(math.sqrt(1 + e) * math.sin(ecc_anomaly / 2),
                             math.sqrt(1 - e) * math.cos(ecc_anomaly / 2))
        r, v = state_from_elements(a_m, h_vec, e_vec, f, mu_m3s2)
        pos.append(r)
        vel.append(v)
    pos, vel = np.array(pos), np.array(vel)
    acc = np.asarray(perturbing_accel(pos), float)
    big_h = np.cross(pos, vel)
    h_dot = np.cross(pos, acc).mean(axis=0) / math.sqrt(mu_m3s2 * a_m)
    e_dot = ((np.cross(acc, big_h) + np.cross(vel, np.cross(pos, acc))) / mu_m3s2).mean(axis=0)
    z = np.array([0.0, 0.0, 1.0])
    return h_dot - frame_rate_rad_s * np.cross(z, h_vec), e_dot - frame_rate_rad_s * np.cross(z, e_vec)


# ----------------------------------------------------------------------------- elements
def state_from_elements(a_m, h_hat, e_vec, true_anomaly_rad, mu_m3s2):
    """Two-body (position (3,), velocity (3,)) from SMA, unit angular momentum and e vector.

    Perifocal axes P̂ = ê (or ŷ × ĥ when e = 0), Q̂ = ĥ × P̂; r = p/(1 + e cos f) (cos f P̂ +
    sin f Q̂), v = √(μ/p)(−sin f P̂ + (e + cos f) Q̂). Non-rotating frame, SI units.
    """
    h_hat = np.asarray(h_hat, float) / np.linalg.norm(h_hat)
    e_vec = np.asarray(e_vec, float)
    e = float(np.linalg.norm(e_vec))
    p_hat = e_vec / e if e > 1e-14 else np.cross([0.0, 1.0, 0.0], h_hat)
    p_hat = p_hat / np.linalg.norm(p_hat)
    q_hat = np.cross(h_hat, p_hat)
    p = a_m * (1.0 - e * e)
    c, s = math.cos(true_anomaly_rad), math.sin(true_anomaly_rad)
    r = p / (1.0 + e * c) * (c * p_hat + s * q_hat)
    v = math.sqrt(mu_m3s2 / p) * (-s * p_hat + (e + c) * q_hat)
    return r, v


def classical_elements(h_vec, e_vec):
    """(inclination, RAAN, argument of periapsis) [rad] of Milankovitch vectors w.r.t. Hill axes.

    Node line n = ẑ × h; RAAN from +x̂ in the x–y plane; ω from the node to ê in the orbit
    plane. A terminator orbit has i = 90°, Ω = ±90°, ω = ±90° (§3.2.1).
    """
    h_vec, e_vec = np.asarray(h_vec, float), np.asarray(e_vec, float)
    h_hat = h_vec / np.linalg.norm(h_vec)
    inc = math.acos(max(-1.0, min(1.0, h_hat[2])))
    node = np.cross([0.0, 0.0, 1.0], h_hat)
    raan = math.atan2(node[1], node[0])
    node_hat = node / np.linalg.norm(node)
    argp = math.atan2(np.dot(np.cross(node_hat, e_vec), h_hat), np.dot(node_hat, e_vec))
    return inc, raan, argp


@dataclass(frozen=True)
class TerminatorOrbitDesign:
    """A frozen terminator-orbit insertion state and the elements it was built from (SI).

    position_m, velocity_m_s: insertion state in the Hill frame (velocity relative to the
    rotating frame, what :class:`gnc_nodes.models.hill.HillFrameDynamics` integrates);
    inertial_velocity_m_s: the same velocity in the non-rotating frame aligned with it.
    semi_major_axis_m: geometric a (the design parameter); element_sma_m: the SMA the state
    was built with (a' for Algorithm 2, a otherwise); strength_angle_rad: Λ (Λ' for
    Algorithm 2); eccentricity: e' of the elements (cos Λ, cos Λ' or cos Λ − ē_p, plus δe'
    with J2/J3; negative if the periapsis flipped, §3.2.3);
    offset_m: x0 along +x̂; h_vec, e_vec: Milankovitch vectors about the offset (h = H/√(μa),
    |h|² + |e|² = 1); inclination/raan/argp_rad w.r.t. Hill axes; true_anomaly_rad: f at
    insertion (0 periapsis, π apoapsis); method: one of :data:`METHODS`.
    """

    position_m: np.ndarray
    velocity_m_s: np.ndarray
    inertial_velocity_m_s: np.ndarray
    semi_major_axis_m: float
    element_sma_m: float
    strength_angle_rad: float
    eccentricity: float
    offset_m: float
    h_vec: np.ndarray
    e_vec: np.ndarray
    inclination_rad: float
    raan_rad: float
    argp_rad: float
    true_anomaly_rad: float
    method: str

    @property
    def state(self):
        """Hill-frame insertion state [x, y, z, vx, vy, vz] (6,) [m, m/s]."""
        return np.concatenate([self.position_m, self.velocity_m_s])


def design_terminator_orbit(a_m, mu_m3s2, srp_accel_m_s2, frame_rate_rad_s, method="algorithm2",
                            sun_pointing=True, at_apoapsis=False, offset_m=None, zonal=None):
    """Terminator-orbit insertion state for geometric SMA a_m [m] (Algorithms 1 and 2).

    mu_m3s2: asteroid GM [m³/s²]; srp_accel_m_s2: SRP magnitude at the present Sun distance
    [m/s²] (C_SRP a_SRP from the filter); frame_rate_rad_s: Ḟ [rad/s]. method: "algorithm2"
    (default, effective SMA), "algorithm1" (x0* plus ē_p), "offset" (x0* only) or "none"
    (elements about the mass centre). sun_pointing: ĥ = −x̂ (toward the Sun, θ* = 90°,
    ê = +ẑ) or ĥ = +x̂ (θ* = 270°). at_apoapsis: insert at f = π (E0 = π in 3.56/3.65)
    instead of f = 0. offset_m overrides x0 (e.g. the Fig. 3.10 sweep) for every method but
    "none". zonal: a :class:`ZonalField` to add the J2/J3 frozen-orbit shift (δe', δθ) of
    :func:`zonal_frozen_correction` to the elements (§3.3.5: elements about x0*, valid to
    first order for 0°/180° obliquity). Returns :class:`TerminatorOrbitDesign`.
    """
    if method not in METHODS:
        raise ValueError(f"method must be one of {METHODS}, got {method!r}")
    scale = effective_sma_scale(a_m, mu_m3s2, srp_accel_m_s2)
    a_el = a_m * scale if method == "algorithm2" else a_m
    lam = srp_strength_angle(a_el, mu_m3s2, srp_accel_m_s2, frame_rate_rad_s)
    e = math.cos(lam)
    if method == "none":
        x0 = 0.0
    elif offset_m is not None:
        x0 = float(offset_m)
    else:
        # Algorithm 2 line 6: x0* "with geometric SMA" (and the e of the design).
        x0 = optimal_offset(a_m, e, mu_m3s2, srp_accel_m_s2, at_apoapsis)
    if method == "algorithm1":
        e = e - offset_eccentricity_bias(x0, a_m, e, at_apoapsis)
    theta = 0.5 * math.pi if sun_pointing else 1.5 * math.pi
    if zonal is not None:
        d_e, d_theta = zonal_frozen_correction(a_el, mu_m3s2, srp_accel_m_s2, frame_rate_rad_s,
                                               zonal, sun_pointing)
        e, theta = e + d_e, theta + d_theta
    h_hat = np.array([-math.sin(theta), 0.0, math.cos(theta)])
    e_hat = np.array([math.cos(theta), 0.0, math.sin(theta)])  # (3.17), (3.27): ê₊ = ŷ × ĥ
    f = math.pi if at_apoapsis else 0.0
    rel_r, v = state_from_elements(a_el, h_hat, e * e_hat, f, mu_m3s2)
    if method == "algorithm2":
        rel_r = rel_r / scale  # Algorithm 2 line 5: R = R'(1 + a⁴a_SRP²/μ²)^{-3/2}, v = v'
    r = rel_r + np.array([x0, 0.0, 0.0])
    omega = np.array([0.0, 0.0, frame_rate_rad_s])
    v_rot = v - np.cross(omega, r)
    h_vec = math.sqrt(1.0 - e * e) * h_hat
    e_vec = e * e_hat
    inc, raan, argp = classical_elements(h_vec, e_vec)
    return TerminatorOrbitDesign(
        position_m=r, velocity_m_s=v_rot, inertial_velocity_m_s=v, semi_major_axis_m=float(a_m),
        element_sma_m=float(a_el), strength_angle_rad=lam, eccentricity=e, offset_m=x0,
        h_vec=h_vec, e_vec=e_vec, inclination_rad=inc, raan_rad=raan, argp_rad=argp,
        true_anomaly_rad=f, method=method)


def design_insertion_at(t_s, orbit, a_m, mu_m3s2, srp_accel_1au_m_s2, c_srp=1.0, **design):
    """Onboard TOI design at time t_s [s] (§6.2.3): :func:`design_terminator_orbit` with the
    SRP magnitude a_SRP = C_SRP a_1AU (1 AU / r_A)² and Ḟ = θ̇ of the asteroid's orbit at t_s.

    orbit: ``state(t) -> OrbitState`` (:class:`gnc_nodes.models.hill.KeplerOrbit`); a_m:
    geometric SMA [m]; mu_m3s2: asteroid GM [m³/s²] (the filter's estimate, else nominal);
    srp_accel_1au_m_s2: nominal spacecraft SRP at 1 AU [m/s²]; c_srp: dimensionless SRP
    scale (estimated, else 1). ``design``: keyword arguments of :func:`design_terminator_orbit`
    (method, sun_pointing, at_apoapsis, ...). Returns :class:`TerminatorOrbitDesign`.
    """
    if not (mu_m3s2 > 0 and c_srp > 0 and srp_accel_1au_m_s2 > 0 and a_m > 0):
        raise ValueError(f"terminator-orbit design needs a_m, mu, C_SRP and a_SRP > 0 (got a = "
                         f"{a_m} m, mu = {mu_m3s2} m^3/s^2, C_SRP = {c_srp}, "
                         f"a_SRP(1 AU) = {srp_accel_1au_m_s2} m/s^2)")
    st = orbit.state(float(t_s))
    a_srp = float(c_srp) * float(srp_accel_1au_m_s2) * (AU_M / st.radius_m) ** 2
    return design_terminator_orbit(a_m, float(mu_m3s2), a_srp, st.anomaly_rate_rad_s, **design)


def osculating_elements(states, mu_m3s2, frame_rates_rad_s, offset_m=0.0, scaled=False):
    """Osculating elements about the point x0 x̂ of Hill-frame states (k, 6) (§3.3.1, Fig. 3.9).

    R = r − x0 x̂; inertial velocity v = v_rot + Ḟ ẑ × r (frame_rates_rad_s scalar or (k,));
    scaled=True uses R' = R r³/R² ("shifted + scaled", Eq. 3.61) for the elements.
    Returns a dict of arrays: sma_m, ecc, e_vec (k, 3), h_vec (k, 3) (h = H/√(μa)),
    inclination_rad, raan_rad, argp_rad.
    """
    x = np.atleast_2d(np.asarray(states, float))
    r, v_rot = x[:, :3], x[:, 3:]
    w = np.broadcast_to(np.asarray(frame_rates_rad_s, float), (len(x),))
    v = v_rot + np.stack([-w * r[:, 1], w * r[:, 0], np.zeros(len(x))], axis=1)
    rel = r - np.array([offset_m, 0.0, 0.0])
    rel_n = np.linalg.norm(rel, axis=1)
    if scaled:
        r_n = np.linalg.norm(r, axis=1)
        rel = rel * (r_n**3 / rel_n**2 / rel_n)[:, None]
        rel_n = np.linalg.norm(rel, axis=1)
    v2 = np.einsum("ij,ij->i", v, v)
    sma = 1.0 / (2.0 / rel_n - v2 / mu_m3s2)
    big_h = np.cross(rel, v)
    e_vec = np.cross(v, big_h) / mu_m3s2 - rel / rel_n[:, None]
    h_vec = big_h / np.sqrt(mu_m3s2 * np.abs(sma))[:, None]
    h_hat = big_h / np.linalg.norm(big_h, axis=1)[:, None]
    inc = np.arccos(np.clip(h_hat[:, 2], -1.0, 1.0))
    node = np.stack([-h_hat[:, 1], h_hat[:, 0], np.zeros(len(x))], axis=1)
    raan = np.arctan2(node[:, 1], node[:, 0])
    node_hat = node / np.linalg.norm(node, axis=1)[:, None]
    argp = np.arctan2(np.einsum("ij,ij->i", np.cross(node_hat, e_vec), h_hat),
                      np.einsum("ij,ij->i", node_hat, e_vec))
    return {"sma_m": sma, "ecc": np.linalg.norm(e_vec, axis=1), "e_vec": e_vec, "h_vec": h_vec,
            "inclination_rad": inc, "raan_rad": raan, "argp_rad": argp}


# ----------------------------------------------------------------------------- propagation helpers
def propagate_samples(dynamics, state, t0_s, times_s, escape_radius_m=None, rtol=None, atol=None):
    """Sampled trajectory of a Hill-frame state under ``dynamics`` (HillFrameDynamics-like).

    times_s: increasing sample times (≥ t0_s) [s]. Integrates ``dynamics.derivative`` with
    DOP853 (tolerances default to the dynamics'). escape_radius_m: stop when |r| exceeds it.
    Returns (t (m,), states (m, 6), escaped: bool); m < len(times_s) if it escaped.
    """
    times_s = np.asarray(times_s, float)
    events = None
    if escape_radius_m is not None:
        def escape(t, y):
            return escape_radius_m - math.sqrt(y[0] ** 2 + y[1] ** 2 + y[2] ** 2)
        escape.terminal, escape.direction = True, -1.0
        events = [escape]
    sol = solve_ivp(lambda t, y: dynamics.derivative(t, y), (float(t0_s), float(times_s[-1])),
                    np.asarray(state, float), method="DOP853", t_eval=times_s,
                    rtol=dynamics.rtol if rtol is None else rtol,
                    atol=dynamics.atol if atol is None else atol, events=events)
    if sol.status < 0:
        raise RuntimeError(f"terminator-orbit propagation failed: {sol.message}")
    return sol.t, sol.y.T.copy(), sol.status == 1


def refine_periodic_orbit(dynamics, state, t0_s=0.0, tol=1e-12):
    """Symmetric periodic orbit near ``state`` (a point with y = 0) by single shooting.

    The circular Hill problem with SRP along x̂ is invariant under (y, t) → (−y, −t), so an
    orbit that crosses the x–z plane perpendicularly (ẋ = ż = 0 at y = 0) twice is periodic.
    Unknowns (x0, ẏ0) with z0 held; conditions ẋ = ż = 0 at the next y = 0 crossing (half a
    period). Only for a circular asteroid orbit (time-invariant dynamics). Returns
    (periodic state (6,), period [s]).
    """
    x_start = np.asarray(state, float).copy()
    speed = max(abs(x_start[4]), 1e-12)
    r0 = float(np.linalg.norm(x_start[:3]))
    t_guess = 2.0 * math.pi * r0 / speed

    def half(unknowns):
        y0 = np.array([unknowns[0], 0.0, x_start[2], 0.0, unknowns[1], 0.0])

        def cross(t, y):
            return y[1]
        cross.terminal, cross.direction = True, -math.copysign(1.0, unknowns[1])
        sol = solve_ivp(lambda t, y: dynamics.derivative(t, y), (t0_s, t0_s + 2.0 * t_guess),
                        y0, method="DOP853", rtol=1e-12, atol=1e-14, events=[cross])
        if sol.status != 1:
            raise RuntimeError("no return to y = 0 within two period guesses")
        yf = sol.y_events[0][0]
        return np.array([yf[3], yf[5]]), float(sol.t_events[0][0] - t0_s)

    scale = np.array([r0, speed])
    sol = root(lambda u: half(u * scale)[0] / speed, np.array([x_start[0], x_start[4]]) / scale,
               method="hybr", tol=tol)
    if not sol.success:
        raise RuntimeError(f"periodic orbit not found: {sol.message}")
    u = sol.x * scale
    _, t_half = half(u)
    return np.array([u[0], 0.0, x_start[2], 0.0, u[1], 0.0]), 2.0 * t_half
