"""Takahashi (2022) Ch. 3: frozen terminator orbits at a Bennu-like body, designed onboard.

Notes ``takahashi_2022_autonomous_exploration.md`` §4.3, §5.1 A2, §5.3. Pure numpy/scipy.

Dynamics (Tab. 3.1, :data:`gnc_nodes.models.small_bodies.BENNU_CH3`): the asteroid on a
Kepler orbit of A = 1.126 AU (circular, or the E = 0.6 variant of §3.3.6), point-mass gravity
μ = 5.2 m³/s², Hill-frame solar tide, far-field SRP of B = 62 kg/m², ρ = 0.4. The onboard
design (:func:`gnc_nodes.flight.terminator_orbit.design_terminator_orbit`) uses only a_SRP
and Ḟ at the insertion time, as a spacecraft would from its estimates.

Two experiments, each a function returning numbers, printed by ``gnc reproduce
terminator-orbits`` next to the thesis's statements and drawn in 3D:

* :func:`four_cases` (§3.3.4, Figs. 3.11-3.12): a = 3 km, 10 orbits, the four initial
  conditions; measure: the drift of the one-orbit-mean eccentricity vector,
  max_k |⟨e⟩_k − ⟨e⟩_1| about each case's orbit centre (smaller = more nearly frozen);
* :func:`eccentric_year` (§3.3.6, Fig. 3.15): E = 0.6, insertion at perihelion, one
  asteroid year, without the offset correction and with Algorithm 2. The thesis gives no
  orbit size; a = 1.4 km is the one at which its own ΔR estimate (Eqs. 3.83-3.84) is the
  printed −0.13 km.
"""
from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np

from gnc_nodes.flight import terminator_orbit as to
from gnc_nodes.models.hill import (HillFrameDynamics, KeplerOrbit, PointMassGravity,
                                   SolarRadiationPressure, SolarTide)
from gnc_nodes.models.small_bodies import BENNU_CH3, MU_SUN_IAU_M3S2

__all__ = ["chapter3_dynamics", "onboard_inputs", "period_s", "per_orbit_means",
           "eccentricity_drift", "four_cases", "eccentric_year", "ECCENTRIC_SMA_M", "main"]

MU = BENNU_CH3.mu_m3s2
MASS_TO_AREA = BENNU_CH3.spacecraft.mass_to_area_kg_m2
REFLECTIVITY = BENNU_CH3.spacecraft.reflectivity
ASTEROID_SMA_M = BENNU_CH3.asteroid.semi_major_axis_m
#: Orbit size of the E = 0.6 case (module docstring).
ECCENTRIC_SMA_M = 1400.0


def chapter3_dynamics(eccentricity=0.0, rtol=1e-10, atol=1e-12):
    """Tab. 3.1 dynamics: KeplerOrbit(1.126 AU, E) + point mass + solar tide + SRP."""
    orbit = KeplerOrbit(ASTEROID_SMA_M, eccentricity, MU_SUN_IAU_M3S2)
    srp_1au = to.srp_acceleration(MASS_TO_AREA, to.AU_M, REFLECTIVITY)
    terms = [PointMassGravity(MU), SolarTide(MU_SUN_IAU_M3S2),
             SolarRadiationPressure(srp_1au, to.AU_M)]
    return HillFrameDynamics(orbit, terms, rtol, atol)


def onboard_inputs(dynamics, t=0.0):
    """(a_SRP [m/s²], Ḟ [rad/s]) at time t [s]: what the spacecraft knows of SRP and the frame."""
    state = dynamics.orbit.state(t)
    return (to.srp_acceleration(MASS_TO_AREA, state.radius_m, REFLECTIVITY),
            state.anomaly_rate_rad_s)


def period_s(a_m):
    """Two-body period about the asteroid [s] of an orbit of SMA a_m [m]."""
    return 2.0 * math.pi * math.sqrt(a_m**3 / MU)


def per_orbit_means(values, samples_per_orbit):
    """Means over consecutive orbits of (k·n + 1, ...) samples (the last sample dropped)."""
    v = np.asarray(values)[:-1]
    return v.reshape(-1, samples_per_orbit, *v.shape[1:]).mean(axis=1)


def eccentricity_drift(trajectory, frame_rate_rad_s, offset_m, samples_per_orbit):
    """max_k |⟨e⟩_k − ⟨e⟩_1| of the one-orbit-mean eccentricity vector about the centre x0 x̂."""
    e_vec = to.osculating_elements(trajectory, MU, frame_rate_rad_s, offset_m=offset_m)["e_vec"]
    means = per_orbit_means(e_vec, samples_per_orbit)
    return float(np.max(np.linalg.norm(means - means[0], axis=1)))


def four_cases(a_m=3000.0, orbits=10, samples_per_orbit=200):
    """§3.3.4: {method: (drift, trajectory (k, 6), design)} for the four initial conditions."""
    dyn = chapter3_dynamics()
    a_srp, frame_rate = onboard_inputs(dyn)
    times = np.linspace(0.0, orbits * period_s(a_m), orbits * samples_per_orbit + 1)
    out = {}
    for method in to.METHODS:
        design = to.design_terminator_orbit(a_m, MU, a_srp, frame_rate, method=method)
        _, traj, _ = to.propagate_samples(dyn, design.state, 0.0, times)
        out[method] = (eccentricity_drift(traj, frame_rate, design.offset_m, samples_per_orbit),
                       traj, design)
    return out


def eccentric_year(a_m=ECCENTRIC_SMA_M, samples=20001):
    """§3.3.6: E = 0.6 from perihelion for one asteroid year; {method: (escaped, time of
    escape or the year [s], min |r|/a, max |r|/a, trajectory)} for "none" and "algorithm2".
    Escape: |r| > 2a (the orbit is then hyperbolic about the body)."""
    dyn = chapter3_dynamics(eccentricity=0.6, rtol=1e-10, atol=1e-10)
    a_srp, frame_rate = onboard_inputs(dyn, 0.0)
    year = np.linspace(0.0, dyn.orbit.period_s, samples)
    out = {}
    for method in ("none", "algorithm2"):
        design = to.design_terminator_orbit(a_m, MU, a_srp, frame_rate, method=method)
        t, traj, escaped = to.propagate_samples(dyn, design.state, 0.0, year,
                                                escape_radius_m=2.0 * a_m)
        radius = np.linalg.norm(traj[:, :3], axis=1) / a_m
        out[method] = (bool(escaped), float(t[-1]), float(radius.min()), float(radius.max()), traj)
    return out


def main(argv=None):
    """``gnc reproduce terminator-orbits [--out DIR]``: both experiments, a table next to the
    thesis's statements, and 3D plots of the orbits (PNG) in DIR."""
    from gnc_nodes.analysis.terminator_plots import plot_terminator_orbit_3d
    parser = argparse.ArgumentParser(prog="gnc reproduce terminator-orbits",
                                     description="Takahashi (2022) Ch. 3 frozen terminator orbits")
    parser.add_argument("--out", default="bags/terminator-orbits", help="folder for the plots")
    args = parser.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    dyn = chapter3_dynamics()
    a_srp, frame_rate = onboard_inputs(dyn)
    lam = to.srp_strength_angle(1000.0, MU, a_srp, frame_rate)
    print("A2 (a = 1 km): thesis a^3 a_SRP/mu ~ 15.6 m, x0* ~ 14.4 m")
    print(f"   a^3 a_SRP/mu = {to.equilibrium_offset(1000.0, MU, a_srp):.2f} m, "
          f"x0* = {to.optimal_offset(1000.0, math.cos(lam), MU, a_srp):.2f} m, "
          f"Lambda = {math.degrees(lam):.2f} deg, e = cos Lambda = {math.cos(lam):.4f}")
    cases = four_cases()
    print("\n§3.3.4, a = 3 km, 10 orbits: each case more nearly frozen than the last "
          "(drift of the mean eccentricity vector)")
    for method, (drift, _, design) in cases.items():
        print(f"   {method:11s} x0 = {design.offset_m:7.1f} m   drift = {drift:.4f}")
    plot_terminator_orbit_3d(cases["algorithm2"][1][:, :3], out / "terminator_3km.png",
                             BENNU_CH3.mean_radius_m, cases["algorithm2"][2].offset_m,
                             title="a = 3 km, 10 orbits (Tab. 3.1 body)", label="Algorithm 2",
                             extra=[(cases["none"][1][:, :3], "no offset")])
    year = eccentric_year()
    print(f"\n§3.3.6, E = 0.6 from perihelion, a = {ECCENTRIC_SMA_M / 1e3:.1f} km, one year: "
          "thesis: without the offset it escapes within one orbit, with Algorithm 2 it stays")
    for method, (escaped, t_end, r_min, r_max, _) in year.items():
        fate = (f"escapes (|r| > 2a) after {t_end / period_s(ECCENTRIC_SMA_M):.2f} two-body periods"
                if escaped else f"stays: {r_min:.2f} a < |r| < {r_max:.2f} a all year")
        print(f"   {method:11s} {fate}")
    plot_terminator_orbit_3d(year["algorithm2"][4][:, :3], out / "terminator_e06_year.png",
                             BENNU_CH3.mean_radius_m, title="E = 0.6, one asteroid year",
                             label="Algorithm 2", extra=[(year["none"][4][:, :3], "no offset")])
    print(f"\nplots: {out / 'terminator_3km.png'}, {out / 'terminator_e06_year.png'}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
