"""Solar radiation pressure on the spacecraft in the asteroid Hill frame (Takahashi 2022 §2.1).

Notes ``takahashi_2022_autonomous_exploration.md`` §1.4 and §7 item 2 (the deliberate
fidelity split): the navigation filter flies the **cannonball** model in its exact form
(Eq. 2.8), the truth simulator an **attitude-dependent box-wing** (two Sun-facing panels
plus six flat bus plates, Eq. 2.10, §6.2.1). Both are
:class:`gnc_nodes.models.hill.AccelerationTerm` subclasses for
:class:`gnc_nodes.models.hill.HillFrameDynamics`.

Geometry in the Hill frame (x̂ from the Sun to the asteroid; notes §1.1): the asteroid→Sun
vector is d = −r_A x̂, so the Sun→spacecraft vector of Eq. 2.8 is r − d = r + r_A x̂, with
r_A the asteroid's heliocentric distance (:class:`gnc_nodes.models.hill.OrbitState`). SI
units throughout (m, s, kg); the thesis's km-based numbers are converted in the tests.
"""
from __future__ import annotations

import numpy as np

from gnc_nodes.models.hill import AU_M, AccelerationTerm, HillFrameDynamics, SolarRadiationPressure

__all__ = ["SOLAR_PRESSURE_1AU_TAKAHASHI_N_M2", "REFLECTIVITY_TAKAHASHI",
           "cannonball_acceleration_1au", "sun_to_spacecraft", "CannonballSRP",
           "asteroid_pointing_attitude", "BoxWingSRP", "mass_to_area_for", "with_box_wing_srp"]

#: P0, solar radiation pressure at 1 AU as printed in Takahashi §2.1 (Eq. 2.8) [N/m²].
SOLAR_PRESSURE_1AU_TAKAHASHI_N_M2 = 4.56e-6
#: Surface reflectivity ρ, "assumed throughout the thesis" (§6.2.1).
REFLECTIVITY_TAKAHASHI = 0.4


def cannonball_acceleration_1au(mass_to_area_kg_m2, reflectivity=REFLECTIVITY_TAKAHASHI,
                                pressure_1au_n_m2=SOLAR_PRESSURE_1AU_TAKAHASHI_N_M2):
    """|a_SRP| at 1 AU, P0 (1 + ρ) A/M [m/s²] (Eq. 2.9 at d = 1 AU).

    mass_to_area_kg_m2 is B = M/A. Check A1 (notes §5.1): B = 50, ρ = 0.4 gives
    1.2768e-7 m/s² = 1.2768e-10 km/s².
    """
    return pressure_1au_n_m2 * (1.0 + reflectivity) / float(mass_to_area_kg_m2)


def sun_to_spacecraft(r, orbit):
    """(û (k, 3), distance (k,) [m]): unit Sun→spacecraft vector r − d = r + r_A x̂ and |r − d|."""
    u = np.array(r, dtype=float)
    u[:, 0] += orbit.radius_m
    dist = np.sqrt(np.einsum("ij,ij->i", u, u))
    return u / dist[:, None], dist


class CannonballSRP(AccelerationTerm):
    """Cannonball SRP, exact form (Eq. 2.8): a = C_SRP K (r − d)/|r − d|³, K = a_1AU (1 AU)².

    accel_1au_m_s2: P0 (1 + ρ) A/M [m/s²] (:func:`cannonball_acceleration_1au`);
    scale: C_SRP, the coefficient the filter estimates (1 for the nominal model).
    Partials: ∂a/∂r = C_SRP K (I − 3ûûᵀ)/|r − d|³ (Eq. 2.19 with the 1/|r − d|³ factor the
    extraction drops, notes §8) and ∂a/∂C_SRP = a / C_SRP (:meth:`scale_partial`).
    """

    def __init__(self, accel_1au_m_s2, scale=1.0, au_m=AU_M):
        self.accel_1au = float(accel_1au_m_s2)
        self.scale = float(scale)
        self.au = float(au_m)

    def scale_partial(self, t, r, v, orbit):
        """∂a/∂C_SRP (k, 3) [m/s²]: the unscaled acceleration."""
        u, dist = sun_to_spacecraft(r, orbit)
        return (self.accel_1au * (self.au / dist) ** 2)[:, None] * u

    def acceleration(self, t, r, v, orbit):
        return self.scale * self.scale_partial(t, r, v, orbit)

    def partials(self, t, r, v, orbit):
        u, dist = sun_to_spacecraft(r, orbit)
        k = self.scale * self.accel_1au * self.au**2 / dist**3
        jac = k[:, None, None] * (np.eye(3) - 3.0 * u[:, :, None] * u[:, None, :])
        return jac, None


def asteroid_pointing_attitude(t, r, v):
    """R_[SO] (k, 3, 3) = R2(el) R3(az − π) (Takahashi §6.2.1, Fig. 6.4).

    Rows are the spacecraft axes in Hill components; axis 1 = −r̂ points at the asteroid,
    axis 3 stays in the plane of r̂ and ẑ. az, el are the azimuth (from +x̂ in the x-y
    plane) and elevation of r.
    """
    r = np.asarray(r, dtype=float)
    az = np.arctan2(r[:, 1], r[:, 0])
    el = np.arctan2(r[:, 2], np.hypot(r[:, 0], r[:, 1]))
    ca, sa, ce, se = np.cos(az), np.sin(az), np.cos(el), np.sin(el)
    out = np.empty((len(r), 3, 3))
    # R3(az − π) = [[−ca, −sa, 0], [sa, −ca, 0], [0, 0, 1]];
    # R2(el) = [[ce, 0, −se], [0, 1, 0], [se, 0, ce]].
    out[:, 0] = np.stack([-ce * ca, -ce * sa, -se], axis=1)
    out[:, 1] = np.stack([sa, -ca, np.zeros_like(ca)], axis=1)
    out[:, 2] = np.stack([-se * ca, -se * sa, ce], axis=1)
    return out


class BoxWingSRP(AccelerationTerm):
    """Truth SRP of the hypothetical box-wing spacecraft (Takahashi §6.2.1, Fig. 6.3).

    Two Sun-facing solar panels modelled as a cannonball, plus a cubic bus of six flat plates
    (normals ±axes of the spacecraft frame) each following Eq. 2.10::

        a_i = (P0/M)(1 AU/|r − d|)² A_i (n̂_i·û) [ρ((2/3)(1 − s) − 2s(n̂_i·û)) n̂_i − (1 − ρs) û]

    for lit plates (n̂_i·û < 0; no self-shadowing), û the Sun→spacecraft direction.

    Area split (notes §1.4 [TYPO?] "42 + 21 = 63 kg/m²"): every surface has the same area,
    so with the spacecraft on the x-axis the lit area is two panels : one bus face; the total
    A/M = 1/B is split into panel_area_share (2/3) for the panels and 1 − panel_area_share
    (1/3) for *each* bus plate. With s = 1 on the x-axis this equals the filter's cannonball
    of M/A = B exactly (the coincidence §6.2.1 states); off the axis more bus faces are lit
    and the filter sees C_SRP > 1.

    The thesis scales Eq. 2.10 by (1 AU/d)² with d the Sun-asteroid distance; here the
    plates use |r − d| and the exact û like :class:`CannonballSRP`, so truth and filter
    differ only by the plates (relative difference of the two choices ~|r|/d ≈ 1e-7).

    attitude: callable (t, r (k, 3), v (k, 3)) -> R_[SO] (k, 3, 3) with rows = spacecraft axes
    in Hill components (default :func:`asteroid_pointing_attitude`). Partials are central
    differences in r (the field is only piecewise smooth where a plate's n̂·û changes sign,
    and its attitude follows r); the truth dynamics need them only for diagnostics.
    """

    def __init__(self, mass_to_area_kg_m2, reflectivity=REFLECTIVITY_TAKAHASHI,
                 specular_fraction=0.9, panel_area_share=2.0 / 3.0,
                 attitude=asteroid_pointing_attitude,
                 pressure_1au_n_m2=SOLAR_PRESSURE_1AU_TAKAHASHI_N_M2, au_m=AU_M,
                 fd_step_m=1e-3):
        self.mass_to_area = float(mass_to_area_kg_m2)
        self.reflectivity = float(reflectivity)
        self.specular = float(specular_fraction)
        self.panel_share = float(panel_area_share)
        self.attitude = attitude
        self.pressure = float(pressure_1au_n_m2)
        self.au = float(au_m)
        self.fd_step = float(fd_step_m)

    @property
    def plate_area_to_mass(self):
        """A_i/M of one bus plate [m²/kg]."""
        return (1.0 - self.panel_share) / self.mass_to_area

    @property
    def panel_area_to_mass(self):
        """A/M of the two panels together [m²/kg]."""
        return self.panel_share / self.mass_to_area

    def acceleration(self, t, r, v, orbit):
        r = np.asarray(r, dtype=float)
        u, dist = sun_to_spacecraft(r, orbit)
        flux = self.pressure * (self.au / dist) ** 2                     # P0 (1 AU/|r−d|)²
        rho, s = self.reflectivity, self.specular
        acc = ((1.0 + rho) * self.panel_area_to_mass * flux)[:, None] * u   # Eq. 2.8 panels
        axes = self.attitude(t, r, v)                                     # (k, 3, 3) rows
        normals = np.concatenate([axes, -axes], axis=1)                   # (k, 6, 3)
        cos_i = np.einsum("kpj,kj->kp", normals, u)                       # n̂_i · û
        lit = cos_i < 0.0
        c = np.where(lit, cos_i, 0.0)
        normal_coef = c * rho * ((2.0 / 3.0) * (1.0 - s) - 2.0 * s * c)   # Eq. 2.10
        sun_coef = -c * (1.0 - rho * s)
        plates = (np.einsum("kp,kpj->kj", normal_coef, normals)
                  + sun_coef.sum(axis=1)[:, None] * u)
        return acc + (self.plate_area_to_mass * flux)[:, None] * plates

    def partials(self, t, r, v, orbit):
        r = np.asarray(r, dtype=float)
        k = len(r)
        jac = np.empty((k, 3, 3))
        h = self.fd_step
        for j in range(3):
            dr = np.zeros(3)
            dr[j] = h
            jac[:, :, j] = (self.acceleration(t, r + dr, v, orbit)
                            - self.acceleration(t, r - dr, v, orbit)) / (2.0 * h)
        return jac, None


def mass_to_area_for(accel_1au_m_s2, reflectivity=REFLECTIVITY_TAKAHASHI,
                     pressure_1au_n_m2=SOLAR_PRESSURE_1AU_TAKAHASHI_N_M2):
    """B = M/A [kg/m²] whose cannonball SRP at 1 AU is accel_1au_m_s2 (inverse of
    :func:`cannonball_acceleration_1au`)."""
    if not accel_1au_m_s2 > 0:
        raise ValueError(f"SRP acceleration at 1 AU must be > 0, got {accel_1au_m_s2!r}")
    return pressure_1au_n_m2 * (1.0 + reflectivity) / float(accel_1au_m_s2)


def with_box_wing_srp(dynamics: HillFrameDynamics, box_wing: BoxWingSRP) -> HillFrameDynamics:
    """The same Hill-frame dynamics with its SRP term(s) (far-field or cannonball) replaced by
    the attitude-dependent box-wing (the truth side of Takahashi's §6.2.1 fidelity split)."""
    srp_types = (SolarRadiationPressure, CannonballSRP, BoxWingSRP)
    kept = [t for t in dynamics.terms if not isinstance(t, srp_types)]
    if len(kept) == len(dynamics.terms):
        raise ValueError("the dynamics have no SRP term to replace by the box-wing model")
    return HillFrameDynamics(dynamics.orbit, [*kept, box_wing], dynamics.rtol, dynamics.atol)
