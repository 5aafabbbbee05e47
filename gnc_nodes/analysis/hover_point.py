"""Hover-point analysis: what hovering at one body-fixed point needs (Broschart 2006 Ch. IV–V).

    gnc analyze hover-point --scenario FILE [--position x,y,z] [--k-thrust K] [--set PATH=VALUE] [--json]
    python -m gnc_nodes.analysis.hover_point --scenario FILE ...

For a :class:`~gnc_nodes.models.body.SmallBody` and a position r (body-fixed, m),
:func:`analyze_hover_point` reports

* the ZVS type from the eigen-structure of ∂²J/∂r² (Eq. 4.33, Table 4.1), eigenvalues
  β1 ≥ β2 ≥ β3 [1/s²] (and in units of ω²), eigenvectors ϑ̂1..ϑ̂3 signed away from the body,
  and the dead-band it needs (1-D planes ⟂ ϑ̂3 for +,+,−; 2-D cylinder about ϑ̂1 for +,−,−;
  3-D sphere for −,−,−; none for +,+,+; §4.2/§4.4) — from
  :mod:`gnc_nodes.models.rotating_frame`;
* R_r (Eq. 2.16), χ = |r|/R_r, Π = 86400 μ/R_r², P(χ, φ) and the ideal daily ΔV of Eq. 5.38
  (point-mass closed form) next to 86400 ||a0|| for the body's own gravity (Eq. 5.37);
* the nominal acceleration a0 = ∂V/∂r (Eq. 5.2) and the open-loop thrust −a0 (Eq. 3.1);
* the altitude along −ϑ̂3 (the §5.4.2 altimeter direction) and along −r̂ (radial);
* the recommended dead-band thrust T_m = k ||a0|| with k = 50–100 (§6.6.1), the
  overshoot d/γ = 1/(k − 1) (Eq. 6.20) and the fixed burn durations t_ΔV = 2 v_n / T_m
  (Eq. 5.45) for a few normal crossing speeds;
* whether IATNS is possible there (â0 toward the body, §3.4.1).

Pure (no ROS); the values are plain floats and lists, ready for JSON.
"""
from __future__ import annotations

import argparse
import json
import math
import sys

import numpy as np

from gnc_nodes.flight.hover_laws import normal_boresight
from gnc_nodes.models import hovering
from gnc_nodes.models import measurements as meas
from gnc_nodes.models.body import radial_altitude
from gnc_nodes.models.rotating_frame import required_deadband

__all__ = ["analyze_hover_point", "format_report", "main", "K_THRUST_RANGE"]

#: Recommended T_m / ||a0|| (§6.6.1: overshoot of 1–2 % of γ, not larger for timing errors).
K_THRUST_RANGE = (50.0, 100.0)
DEFAULT_NORMAL_SPEEDS_M_S = (0.001, 0.005, 0.015, 0.03)

_DEADBAND_TEXT = {
    0: "none (+,+,+: no motion possible, Table 4.1)",
    1: "1-D: two planes normal to theta3 (Eq. 4.9)",
    2: "2-D: cylinder about theta1 (Eq. 4.10)",
    3: "3-D: sphere (Eq. 4.11)",
    None: "undefined: on a ZVS region border, move the hover point (§4.1)",
}


def analyze_hover_point(body, r, k_thrust=80.0, normal_speeds_m_s=DEFAULT_NORMAL_SPEEDS_M_S):
    """Hovering requirements at body-fixed position r (3,) [m] over ``body`` (SmallBody).

    k_thrust: nominal T_m/||a0|| for the burn-duration table (the range 50–100 is always
    reported); normal_speeds_m_s: crossing speeds along the control axis [m/s] for Eq. 5.45.
    Returns a dict (keys carry units); see the module docstring.
    """
    r = np.array(r, float).reshape(3)
    if not np.all(np.isfinite(r)) or not np.linalg.norm(r) > 0.0:
        raise ValueError("position must be a finite, non-zero 3-vector [m]")
    k_thrust = float(k_thrust)
    if not k_thrust > 1.0:
        raise ValueError("k_thrust must exceed 1 (T_m > ||a0||)")
    dyn = body.dynamics
    mu, w = float(body.gm), float(body.spin_rate)
    rn = float(np.linalg.norm(r))
    lat = math.asin(r[2] / rn)
    lon = math.atan2(r[1], r[0])
    rr = float(hovering.resonance_radius(mu, w))
    chi = rn / rr
    inside = bool(np.asarray(body.shape.contains(r[None, :])).reshape(-1)[0])

    sig = dyn.zvs_signature(r)
    dim, axis = required_deadband(sig)
    theta = sig.eigenvectors                                   # columns ϑ̂1, ϑ̂2, ϑ̂3
    a0 = np.asarray(dyn.acceleration(r, np.zeros(3), np.zeros(3)), float)   # ∂V/∂r (Eq. 5.2)
    a0_norm = float(np.linalg.norm(a0))
    a0_hat = a0 / a0_norm if a0_norm > 0 else np.zeros(3)

    h_theta3 = float(meas.altimeter_range(body.shape, r, -theta[:, 2]))
    h_radial = float(np.asarray(radial_altitude(body, r)).reshape(-1)[0])
    h_normal = float("nan")
    iatns_ok = False
    if not inside:
        try:
            s_n = normal_boresight(body.shape, r)
            h_normal, n_hat = meas.altimeter_range_normal(body.shape, r, s_n)
            iatns_ok = bool(a0_hat @ n_hat < 0.0)
        except ValueError:
            pass

    pi_scale = float(hovering.hover_cost_scale(mu, w))
    p_coef = float(hovering.position_coefficient(chi, lat))
    dv_point_mass = float(hovering.ideal_delta_v_per_day(mu, w, r))
    dv_model = a0_norm * hovering.SECONDS_PER_DAY

    k_lo, k_hi = K_THRUST_RANGE
    t_m = k_thrust * a0_norm
    speeds = [float(v) for v in normal_speeds_m_s]
    return {
        "body_name": body.name,
        "body_model": body.model,
        "gm_m3_s2": mu,
        "spin_rate_rad_s": w,
        "spin_period_s": 2.0 * math.pi / w,
        "position_m": r.tolist(),
        "radius_m": rn,
        "latitude_deg": math.degrees(lat),
        "longitude_deg": math.degrees(lon),
        "inside_body": inside,
        "resonance_radius_m": rr,
        "chi": chi,
        "zvs_type": sig.signs,
        "zvs_eigenvalues_s2": sig.eigenvalues.tolist(),
        "zvs_eigenvalues_omega2": (sig.eigenvalues / w ** 2).tolist(),
        "theta1": theta[:, 0].tolist(),
        "theta2": theta[:, 1].tolist(),
        "theta3": theta[:, 2].tolist(),
        "deadband_dimension": dim,
        "deadband": _DEADBAND_TEXT[dim],
        "deadband_axis": None if axis is None else axis.tolist(),
        "nominal_acceleration_m_s2": a0.tolist(),
        "nominal_acceleration_norm_m_s2": a0_norm,
        "open_loop_thrust_m_s2": (-a0).tolist(),
        "a0_theta3_angle_deg": (math.degrees(math.acos(np.clip(-a0_hat @ theta[:, 2], -1.0, 1.0)))
                                if a0_norm > 0 else float("nan")),
        "altitude_theta3_m": h_theta3,
        "altitude_radial_m": h_radial,
        "altitude_normal_m": float(h_normal),
        "iatns_possible": iatns_ok,
        "cost_scale_m_s_per_day": pi_scale,
        "position_coefficient": p_coef,
        "ideal_delta_v_per_day_point_mass_m_s": dv_point_mass,
        "ideal_delta_v_per_day_m_s": dv_model,
        "k_thrust_range": [k_lo, k_hi],
        "thrust_range_m_s2": [k_lo * a0_norm, k_hi * a0_norm],
        "overshoot_range": [float(hovering.overshoot_fraction(k_lo)),
                            float(hovering.overshoot_fraction(k_hi))],
        "k_thrust": k_thrust,
        "thrust_m_s2": t_m,
        "overshoot": float(hovering.overshoot_fraction(k_thrust)),
        "normal_speeds_m_s": speeds,
        "burn_durations_s": [2.0 * v / t_m if t_m > 0 else float("inf") for v in speeds],
    }


def _vec(v, fmt="{:+.3f}"):
    return "[" + ", ".join(fmt.format(x) for x in v) + "]"


def format_report(result: dict) -> str:
    """Human-readable table of an :func:`analyze_hover_point` result."""
    d = result
    w2 = d["spin_rate_rad_s"] ** 2
    rows = [
        ("body", f"{d['body_name']} ({d['body_model']}), GM {d['gm_m3_s2']:.4g} m^3/s^2, "
                 f"spin period {d['spin_period_s'] / 3600.0:.3f} h"),
        ("position [m]", _vec(d["position_m"], "{:.1f}") +
         f"  |r| {d['radius_m']:.1f} m, lat {d['latitude_deg']:.2f} deg, "
         f"lon {d['longitude_deg']:.2f} deg" + ("  ** INSIDE THE BODY **" if d["inside_body"] else "")),
        ("resonance radius R_r", f"{d['resonance_radius_m']:.1f} m  (Eq. 2.16);  "
                                 f"chi = |r|/R_r = {d['chi']:.4f}"),
        ("", ""),
        ("ZVS type", f"{d['zvs_type']}  (eig of d2J/dr2, Eq. 4.33, Table 4.1)"),
        ("eigenvalues [1/s^2]", _vec(d["zvs_eigenvalues_s2"], "{:+.3e}")),
        ("eigenvalues [omega^2]", _vec(d["zvs_eigenvalues_omega2"], "{:+.4f}")),
        ("theta1", _vec(d["theta1"])),
        ("theta2", _vec(d["theta2"])),
        ("theta3 (away from body)", _vec(d["theta3"])),
        ("dead-band needed", d["deadband"] + ("" if d["deadband_axis"] is None else
                                              "  axis " + _vec(d["deadband_axis"]))),
        ("", ""),
        ("nominal accel a0 [m/s^2]", _vec(d["nominal_acceleration_m_s2"], "{:+.4e}") +
         f"  ||a0|| = {d['nominal_acceleration_norm_m_s2']:.4e}  (Eq. 5.2)"),
        ("open-loop thrust [m/s^2]", _vec(d["open_loop_thrust_m_s2"], "{:+.4e}") + "  (Eq. 3.1)"),
        ("angle(-a0, theta3)", f"{d['a0_theta3_angle_deg']:.2f} deg"),
        ("altitude along -theta3", f"{d['altitude_theta3_m']:.1f} m"),
        ("altitude radial (-r)", f"{d['altitude_radial_m']:.1f} m"),
        ("altitude along normal", f"{d['altitude_normal_m']:.1f} m;  IATNS possible: "
                                  f"{'yes' if d['iatns_possible'] else 'no (a0 points away, §3.4.1)'}"),
        ("", ""),
        ("cost scale Pi", f"{d['cost_scale_m_s_per_day']:.4g} m/s/day  (86400 mu/R_r^2)"),
        ("position coeff. P(chi,phi)", f"{d['position_coefficient']:.4f}  (Eq. 5.38)"),
        ("ideal dV/day, Eq. 5.38", f"{d['ideal_delta_v_per_day_point_mass_m_s']:.4g} m/s  (point mass)"),
        ("ideal dV/day, ||a0||*1 d", f"{d['ideal_delta_v_per_day_m_s']:.4g} m/s  "
                                     "(Eq. 5.37, this gravity model)"),
        ("", ""),
        ("thrust T_m (k=50-100)", f"{d['thrust_range_m_s2'][0]:.4e} - "
                                  f"{d['thrust_range_m_s2'][1]:.4e} m/s^2;"
                                  f"  overshoot d/gamma {100 * d['overshoot_range'][0]:.2f} - "
                                  f"{100 * d['overshoot_range'][1]:.2f} %  (Eq. 6.20)"),
        (f"nominal k = {d['k_thrust']:g}", f"T_m = {d['thrust_m_s2']:.4e} m/s^2, "
                                           f"overshoot {100 * d['overshoot']:.2f} %"),
    ]
    for v, t in zip(d["normal_speeds_m_s"], d["burn_durations_s"]):
        rows.append((f"  burn t_dV at v_n={100 * v:g} cm/s", f"{t:.4f} s  (Eq. 5.45)"))
    width = max(len(k) for k, _ in rows)
    lines = [f"Hover point analysis (Broschart 2006, Ch. IV-V; omega^2 = {w2:.4e} 1/s^2)"]
    lines += [f"  {k:<{width}}  {v}" if k else "" for k, v in rows]
    return "\n".join(lines)


def _json_safe(value):
    """NaN/inf -> None, recursively (strict JSON)."""
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: _json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_json_safe(v) for v in value]
    return value


def _position(text):
    try:
        vals = [float(x) for x in text.replace(" ", "").split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected x,y,z in metres, got {text!r}") from None
    if len(vals) != 3:
        raise argparse.ArgumentTypeError(f"expected three comma-separated values, got {text!r}")
    return vals


def build_parser(prog="gnc analyze hover-point"):
    p = argparse.ArgumentParser(prog=prog, description="ZVS type, dead-band, cost and thrust "
                                "sizing for hovering at one body-fixed point (Broschart 2006)")
    p.add_argument("--scenario", required=True, metavar="FILE",
                   help="scenario YAML; its body block defines the small body")
    p.add_argument("--position", type=_position, default=None, metavar="X,Y,Z",
                   help="body-fixed position [m] (default: the scenario's hover point); "
                        "for a negative first value write --position=-1,2,3")
    p.add_argument("--k-thrust", type=float, default=None, metavar="K",
                   help="nominal T_m/||a0|| (default: the scenario's thrust_to_gravity_ratio)")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="PATH=VALUE",
                   help="override a scenario value, e.g. body.density_kg_m3=2000; repeatable")
    p.add_argument("--json", action="store_true", help="print the result as JSON")
    return p


def main(argv=None) -> int:
    """``gnc analyze hover-point``; returns the exit code (2 on input errors)."""
    from gnc_nodes.models.body import make_body
    from gnc_nodes.scenario import ScenarioError, body_parameters, load_scenario

    args = build_parser().parse_args(argv)
    try:
        scenario, base = load_scenario(args.scenario, args.overrides)
        bp = body_parameters(scenario, base)
        body = make_body(bp["body.model"], **{k.split(".", 1)[1]: v for k, v in bp.items()
                                             if k != "body.model"})
        guidance = scenario.nodes.guidance
        position = args.position if args.position is not None else guidance.hover_point_m
        k = args.k_thrust if args.k_thrust is not None else guidance.thrust_to_gravity_ratio
        result = analyze_hover_point(body, position, k_thrust=k)
    except (ScenarioError, ValueError, FileNotFoundError) as exc:
        print(f"gnc analyze hover-point: {exc}", file=sys.stderr)
        return 2
    result["scenario"] = str(args.scenario)
    print(json.dumps(_json_safe(result), indent=2) if args.json else format_report(result))
    return 0


if __name__ == "__main__":
    sys.exit(main())
