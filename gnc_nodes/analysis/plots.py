"""Post-run PNG plots of one run (matplotlib, Agg canvas, no display, no pyplot state).

Frame: small-body-fixed rotating frame (or the asteroid's Hill frame where the scenario flies
there, ``body_frame`` of the scenario info); time axes in hours since the first
truth sample. Every function writes one file and returns its path; a panel
without data in the bag says so instead of failing.

scenario_info keys used (optional): hover_point_m (3,) [m]; semi_axes_m (3,)
[m] (ellipsoid outline) or shape_vertices_m (N, 3) [m] (polyhedron outline:
convex hull of the projected vertices, turned by hill_from_body_at_start (3, 3) when the Hill
body has its real pole); score_after_s [s]; plus those of
:func:`gnc_nodes.analysis.summary.delta_v_summary` for the ideal-cost line.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.patches import Ellipse, Polygon

from . import scoring
from .summary import burn_intervals, coast_frames, delta_v_summary, hover_altitude

DPI = 120
PROJECTIONS = ((0, 1), (0, 2), (1, 2))
AXIS = "xyz"


def _fig(w=12.0, h=7.0, **kw) -> Figure:
    fig = Figure(figsize=(w, h), layout="constrained", **kw)
    FigureCanvasAgg(fig)
    return fig


def _save(fig: Figure, path: Path) -> Path:
    fig.savefig(path, dpi=DPI)
    return path


def _hours(run, t):
    return (np.asarray(t, float) - run.t_span[0]) / 3600.0


def _no_data(ax, what):
    ax.text(0.5, 0.5, f"no {what} in the bag", ha="center", va="center", transform=ax.transAxes,
            color="0.4")


def _legend(ax, loc="best"):
    if ax.get_legend_handles_labels()[0]:
        ax.legend(loc=loc, fontsize=8)


def _fig_legend(fig, ax, ncols=6):
    """Legend below the axes (outside the data)."""
    handles, labels = ax.get_legend_handles_labels()
    if handles:
        fig.legend(handles, labels, loc="outside lower center", ncols=min(ncols, len(handles)), fontsize=8)


def _title(run, info, what):
    name = info.get("name", info.get("scenario")) or run.path.parent.name
    return f"{what} — {name} ({run.spacecraft})"


# --------------------------------------------------------------------------- trajectory
def _outline(ax, info, i, j, scale):
    """Body outline in projection (i, j): ellipse from semi axes or hull of shape vertices."""
    if info.get("semi_axes_m") is not None:
        a = np.asarray(info["semi_axes_m"], float) / scale
        ax.add_patch(Ellipse((0, 0), 2 * a[i], 2 * a[j], fc="0.85", ec="0.4", lw=1, label="body"))
    elif info.get("shape_vertices_m") is not None:
        from scipy.spatial import ConvexHull
        p = np.asarray(info["shape_vertices_m"], float)
        if info.get("hill_from_body_at_start") is not None:    # body axes -> Hill axes
            p = p @ np.asarray(info["hill_from_body_at_start"], float).T
        p = p[:, [i, j]] / scale
        hull = ConvexHull(p)
        ax.add_patch(Polygon(p[hull.vertices], closed=True, fc="0.85", ec="0.4", lw=1, label="body"))


def plot_trajectory(run, path, info) -> Path:
    """Trajectory in the flight frame (body-fixed, or the Hill frame with the body outline at
    its t = 0 orientation about Hill +z, or at the start with the real pole): x-y, x-z, y-z projections (top: with body; bottom: about the hover
    point, or the mean position of a coasting run)."""
    fig = _fig(13, 8.5)
    axes = fig.subplots(2, 3)
    hill = info.get("body_frame") == "hill"
    fig.suptitle(_title(run, info, "Hill-frame trajectory (x: Sun to asteroid)" if hill
                        else "Body-fixed trajectory"))
    r = run.segment.r if len(run.segment) else run.truth.r
    r0 = (np.asarray(info["hover_point_m"], float)
          if info.get("hover_point_m") is not None and info.get("guidance_mode") != "coast" else None)
    ext = max([np.abs(r).max() if len(r) else 0.0, np.abs(r0).max() if r0 is not None else 0.0,
               np.max(info.get("semi_axes_m") or [0.0])])
    scale, unit = (1e3, "km") if ext > 5e3 else (1.0, "m")
    for k, (i, j) in enumerate(PROJECTIONS):
        ax, az = axes[0, k], axes[1, k]
        _outline(ax, info, i, j, scale)
        if not len(r):
            _no_data(ax, "truth trajectory")
            _no_data(az, "truth trajectory")
            continue
        ax.plot(r[:, i] / scale, r[:, j] / scale, lw=1, color="C0", label="trajectory")
        ax.plot(*(r[0, [i, j]] / scale), "o", color="C2", ms=5, label="start")
        ax.plot(*(r[-1, [i, j]] / scale), "s", color="C3", ms=5, label="end")
        centre = r0 if r0 is not None else r.mean(axis=0)
        if r0 is not None:
            ax.plot(*(r0[[i, j]] / scale), "*", color="k", ms=11, label="hover point $r_0$")
        ax.set_aspect("equal", adjustable="datalim")
        ax.set(xlabel=f"{AXIS[i]} [{unit}]", ylabel=f"{AXIS[j]} [{unit}]", title=f"{AXIS[i]}–{AXIS[j]} projection")
        ax.grid(alpha=0.3)
        d = r - centre
        az.plot(d[:, i], d[:, j], lw=1, color="C0")
        az.plot(*d[0, [i, j]], "o", color="C2", ms=5)
        az.plot(*d[-1, [i, j]], "s", color="C3", ms=5)
        az.plot(0, 0, "*", color="k", ms=11)
        az.set_aspect("equal", adjustable="datalim")
        ref = "r_0" if r0 is not None else r"\bar r"
        az.set(xlabel=f"$\\Delta${AXIS[i]} [m]", ylabel=f"$\\Delta${AXIS[j]} [m]",
               title=f"zoom: offset from ${ref}$ ({AXIS[i]}–{AXIS[j]})")
        az.grid(alpha=0.3)
    _fig_legend(fig, axes[0, 0])
    return _save(fig, path)


# --------------------------------------------------------------------------- estimation error
def plot_estimation_error(run, path, info) -> Path:
    """Position [m] and velocity [mm/s] error per axis with +/-3 sigma envelopes (6 panels)."""
    fig = _fig(13, 8.5)
    axes = fig.subplots(3, 2, sharex=True)
    frame = "Hill frame" if info.get("body_frame") == "hill" else "body-fixed frame"
    fig.suptitle(_title(run, info, f"Estimation error (estimate − truth), {frame}"))
    al = scoring.align_run(run) if len(run.estimates) and len(run.truth) else None
    t_from = run.t_span[0] + float(info.get("score_after_s", 3600.0))
    for col, (names, scale, unit) in enumerate(((scoring.POSITION_NAMES, 1.0, "m"),
                                                (scoring.VELOCITY_NAMES, 1e3, "mm/s"))):
        for row, name in enumerate(names):
            ax = axes[row, col]
            ax.set_ylabel(f"{name} error [{unit}]")
            ax.grid(alpha=0.3)
            if al is None or name not in al.names or not len(al.t):
                _no_data(ax, "matched estimates")
                continue
            k = al.names.index(name)
            th = _hours(run, al.t)
            e, s3 = al.error[:, k] * scale, 3 * al.sigma[:, k] * scale
            ax.fill_between(th, -s3, s3, color="C1", alpha=0.25, lw=0, label=r"$\pm3\sigma$ (filter)")
            ax.plot(th, e, color="C0", lw=1, label="error")
            m = al.t >= t_from
            if m.any():
                frac = np.mean(np.abs(e[m]) <= s3[m])
                rms = np.sqrt(np.mean(e[m] ** 2))
                ax.set_title(f"{name}: RMS {rms:.3g} {unit}, {100 * frac:.1f}% inside 3σ (after window)",
                             fontsize=9)
            if t_from > run.t_span[0]:
                ax.axvline(_hours(run, t_from), color="0.4", ls=":", lw=1, label="scoring starts")
            lim = np.nanpercentile(np.abs(np.concatenate([e[m] if m.any() else e, s3[m] if m.any() else s3])), 99.5)
            if np.isfinite(lim) and lim > 0:
                ax.set_ylim(-1.6 * lim, 1.6 * lim)
    _legend(axes[0, 0], loc="upper right")
    for ax in axes[-1]:
        ax.set_xlabel("time since start [h]")
    return _save(fig, path)


# --------------------------------------------------------------------------- parameters
PARAMETER_UNITS = {"c_srp": (1.0, "-"), "radius": (1.0, "m"), "mu": (1.0, "m³/s²")}


def plot_parameter_errors(run, path, info) -> Path:
    """Error of each estimated filter parameter (C_SRP, R, μ: the estimate's states named in
    the info's ``parameter_truth``) with its ±3σ envelope, one panel each."""
    est = run.estimates
    pe = scoring.parameter_errors(est.t, est.x, est.P, est.state_names,
                                  info.get("parameter_truth") or {})
    fig = _fig(12, 2.6 * max(len(pe.names), 1) + 1.0)
    axes = np.atleast_1d(fig.subplots(max(len(pe.names), 1), 1, sharex=True))
    fig.suptitle(_title(run, info, "Parameter estimation error (estimate − truth)"))
    if not pe.names:
        _no_data(axes[0], "estimated parameters")
    for k, (ax, name) in enumerate(zip(axes, pe.names)):
        scale, unit = PARAMETER_UNITS.get(name, (1.0, "SI"))
        th = _hours(run, pe.t)
        e, s3 = pe.error[:, k] * scale, 3 * pe.sigma[:, k] * scale
        ax.fill_between(th, -s3, s3, color="C1", alpha=0.25, lw=0, label=r"$\pm3\sigma$ (filter)")
        ax.plot(th, e, color="C0", lw=1, label="error")
        ax.axhline(0.0, color="0.4", lw=0.6)
        ax.set_ylabel(f"{name} error [{unit}]")
        u = "" if unit == "-" else f" {unit}"
        ax.set_title(f"{name}: truth {pe.truth[k]:.6g}{u}, final error {e[-1]:.3g}, "
                     f"final 1σ {s3[-1] / 3:.3g} (initial {s3[0] / 3:.3g})", fontsize=9)
        ax.grid(alpha=0.3)
    _legend(axes[0], loc="upper right")
    axes[-1].set_xlabel("time since start [h]")
    return _save(fig, path)


# --------------------------------------------------------------------------- altitude
def plot_altitude(run, path, info) -> Path:
    """Altitude vs time with the dead band h0 +/- gamma shaded and burn starts marked."""
    fig = _fig(12, 5.5)
    ax = fig.subplots()
    fig.suptitle(_title(run, info, "Hover altitude and dead band"))
    tr, g = run.truth, run.guidance
    ax.set(xlabel="time since start [h]", ylabel="altitude [m]")
    ax.grid(alpha=0.3)
    if not len(tr) and not len(g) and not len(run.lidar):
        _no_data(ax, "truth, lidar or guidance data")
        return _save(fig, path)
    if len(g):
        tg = _hours(run, g.t)
        lo, hi = g.altitude_target - g.deadband_half_width, g.altitude_target + g.deadband_half_width
        ax.fill_between(tg, lo, hi, step="post", color="C2", alpha=0.18, lw=0,
                        label=r"dead band $h_0\pm\gamma$")
        ax.step(tg, g.altitude_target, where="post", color="C2", lw=1, ls="--", label="target $h_0$")
        ax.plot(tg, g.altitude_estimate, ".", color="C1", ms=3, label="guidance estimate (frame start)")
    alt_t, alt, src = hover_altitude(run)
    labels = {"lidar_true_range": "truth altitude along boresight (lidar true range)",
              "truth_radial": "truth altitude (radial)", "guidance_estimate": "guidance estimate"}
    if src != "guidance_estimate" and len(alt_t):
        ax.plot(_hours(run, alt_t), alt, color="C0", lw=1.2, label=labels[src])
    if src == "lidar_true_range" and len(tr) and np.isfinite(tr.altitude).any():
        ax.plot(_hours(run, tr.t), tr.altitude, color="0.5", lw=0.8, ls="--",
                label="truth altitude (radial, frame ends)")
    start, _ = burn_intervals(run)
    if len(start) and len(alt_t):
        ax.plot(_hours(run, start), np.interp(start, alt_t, alt), "v", color="C3", ms=6,
                label=f"burn start ({len(start)})")
    _fig_legend(fig, ax)
    return _save(fig, path)


# --------------------------------------------------------------------------- delta-v
def plot_delta_v(run, path, info) -> Path:
    """Cumulative delta-v [m/s] vs time, commanded total, and the ideal hovering-cost line."""
    fig = _fig(12, 5.5)
    ax = fig.subplots()
    fig.suptitle(_title(run, info, "Cumulative ΔV"))
    ax.set(xlabel="time since start [h]", ylabel="cumulative ΔV [m/s]")
    ax.grid(alpha=0.3)
    tr, g = run.truth, run.guidance
    if not len(tr):
        _no_data(ax, "truth state")
        return _save(fig, path)
    dv = delta_v_summary(run, info)
    th = _hours(run, tr.t)
    per_day = dv["delta_v_per_day_m_s"]
    ax.plot(th, tr.delta_v - tr.delta_v[0], color="C0", lw=1.5,
            label=f"truth ΔV ({per_day:.4g} m/s/day)" if np.isfinite(per_day) else "truth ΔV")
    if len(g):
        ax.step(_hours(run, g.t), g.delta_v_commanded_total, where="post", color="C1", lw=1, ls="--",
                label="commanded (guidance)")
    ideal = dv["ideal_delta_v_per_day_m_s"]
    if ideal:
        src = "|a0|·86400 s" if dv["ideal_source"] == "nominal_acceleration" else "Broschart Table 5.1"
        ax.plot(th, ideal * (tr.t - tr.t[0]) / 86400.0, color="k", lw=1, ls=":",
                label=f"ideal cost, {src} ({ideal:.4g} m/s/day)")
    _legend(ax, loc="upper left")
    return _save(fig, path)


# --------------------------------------------------------------------------- Jacobi constant
def plot_jacobi(run, path, info) -> Path:
    """Jacobi constant J - J0 [m^2/s^2] vs time; burn starts marked; coast-only cumulative drift."""
    fig = _fig(12, 5.5)
    ax = fig.subplots()
    fig.suptitle(_title(run, info, "Jacobi constant drift (conserved only between burns)"))
    ax.set(xlabel="time since start [h]", ylabel="$J - J_0$ [m²/s²]")
    ax.grid(alpha=0.3)
    tr = run.truth
    if not len(tr):
        _no_data(ax, "truth state")
        return _save(fig, path)
    th, dj = _hours(run, tr.t), tr.jacobi - tr.jacobi[0]
    ax.plot(th, dj, color="C0", lw=1.2, label="$J - J_0$ (all frames)")
    start, _ = burn_intervals(run)
    if len(start):
        ax.plot(_hours(run, start), np.interp(start, tr.t, dj), "v", color="C3", ms=5,
                label=f"burn start ({len(start)})")
    coast = coast_frames(run)
    if coast is not None and coast.any():
        # integrator / model drift over coast frames only: own scale (burn jumps dwarf it)
        step = np.diff(tr.jacobi, prepend=tr.jacobi[0])
        ax2 = ax.twinx()
        ax2.plot(th, np.cumsum(np.where(coast, step, 0.0)), color="C2", lw=1, ls="--",
                 label="cumulative drift over coast frames only (right axis)")
        ax2.set_ylabel("coast-only drift [m²/s²]", color="C2")
        ax2.tick_params(axis="y", colors="C2")
        h1, l1 = ax.get_legend_handles_labels()
        h2, l2 = ax2.get_legend_handles_labels()
        ax.legend(h1 + h2, l1 + l2, loc="upper left", fontsize=8)
    else:
        _legend(ax, loc="upper left")
    return _save(fig, path)


# --------------------------------------------------------------------------- descent
def _tangent_basis(n):
    """Two unit vectors spanning the plane normal to n (3,)."""
    n = np.asarray(n, float) / np.linalg.norm(n)
    e1 = np.cross(n, [0.0, 0.0, 1.0] if abs(n[2]) < 0.9 else [1.0, 0.0, 0.0])
    e1 /= np.linalg.norm(e1)
    return e1, np.cross(n, e1)


def plot_descent(run, path, info) -> Path:
    """Descent to touchdown: speed relative to the surface (total and along the touchdown
    normal) vs time, and, in the tangent plane at the contact point, the truth ground track,
    the aim point, the contact point and the navigation filter's 1σ/3σ position ellipses at its
    last estimate before touchdown (Broschart §6.5–6.6 style)."""
    fig = _fig(13, 5.5)
    ax_v, ax_p = fig.subplots(1, 2, width_ratios=[1.6, 1.0])
    fig.suptitle(_title(run, info, "Descent to touchdown"))
    td, seg = run.touchdown, run.segment
    if td is None or not len(seg):
        _no_data(ax_v, "touchdown record or truth segments")
        return _save(fig, path)
    n = td.normal
    th = _hours(run, seg.t)
    ax_v.plot(th, np.linalg.norm(seg.v, axis=1) * 100, color="C0", lw=1.2, label="speed |v|")
    ax_v.plot(th, -(seg.v @ n) * 100, color="C1", lw=1, label="descent rate −v·n̂ (touchdown normal)")
    ax_v.plot(_hours(run, [td.t]), [td.speed * 100], "X", color="C3", ms=9,
              label=f"touchdown: {td.speed * 100:.2f} cm/s (normal {-td.normal_speed * 100:.2f}, "
                    f"tangential {td.tangential_speed * 100:.2f})")
    ax_v.set(xlabel="time since start [h]", ylabel="speed relative to the surface [cm/s]")
    ax_v.grid(alpha=0.3)
    _legend(ax_v, loc="upper left")

    e1, e2 = _tangent_basis(n)
    plane = np.column_stack([e1, e2])                # (3, 2): body frame -> tangent plane

    def to_plane(r):
        return (np.atleast_2d(r) - td.r) @ plane
    track = to_plane(seg.r)
    ax_p.plot(track[:, 0], track[:, 1], color="C0", lw=1, label="truth ground track")
    ax_p.plot(0.0, 0.0, "X", color="C3", ms=9, label="contact point")
    if td.target is not None:
        tgt = to_plane(td.target)[0]
        ax_p.plot(*tgt, "*", color="k", ms=11, label=f"aim point (miss {td.miss_distance:.2f} m)")
    est = run.estimates
    before = np.flatnonzero(est.t <= td.t + 1e-9) if len(est) else np.empty(0, int)
    if len(before):
        k = int(before[-1])
        centre = to_plane(est.x[k, :3])[0]
        cov = plane.T @ est.P[k, :3, :3] @ plane
        vals, vecs = np.linalg.eigh(cov)
        angle = float(np.degrees(np.arctan2(vecs[1, 1], vecs[0, 1])))
        for m, ls in ((1, "-"), (3, "--")):
            ax_p.add_patch(Ellipse(centre, 2 * m * np.sqrt(max(vals[1], 0.0)),
                                   2 * m * np.sqrt(max(vals[0], 0.0)), angle=angle, fill=False,
                                   ec="C2", ls=ls, lw=1.2, label=f"filter {m}σ at t = {est.t[k]:.0f} s"))
        ax_p.plot(*centre, "+", color="C2", ms=9, label="filter estimate")
    ax_p.set(xlabel="tangent plane at contact, e₁ [m]", ylabel="e₂ [m]")
    ax_p.set_aspect("equal", adjustable="datalim")
    ax_p.grid(alpha=0.3)
    handles, labels = ax_p.get_legend_handles_labels()
    ax_p.legend(handles, labels, loc="upper center", bbox_to_anchor=(0.5, -0.15), ncols=2, fontsize=8)
    return _save(fig, path)


# --------------------------------------------------------------------------- command table
def plot_command_table(run, path, info) -> Path:
    """Command-table timeline (issue #6 item 8): row index and event-surface value of the
    guidance status per frame, the predicted / locked event times, and the burns by source."""
    from .summary import command_table_events
    fig = _fig(12, 7.5)
    ax_row, ax_s = fig.subplots(2, 1, sharex=True)
    fig.suptitle(_title(run, info, "Command-table timeline"))
    g = run.guidance
    if not len(g) or (g.table_row < 0).all() and not g.table_completed.any():
        _no_data(ax_row, "command-table guidance status")
        return _save(fig, path)
    th = _hours(run, g.t)
    row = np.where(g.table_row >= 0, g.table_row + 1.0, np.nan)
    ax_row.step(th, row, where="post", color="C0", lw=1.2, label="row (1-based)")
    ax_row.fill_between(th, 0, np.nanmax(row) + 1 if np.isfinite(row).any() else 1,
                        where=g.burn_locked, step="post", color="C1", alpha=0.15,
                        label="burn time locked")
    colors = {"primary": "C2", "alternative": "C4", "backup": "C3", "contingency": "r"}
    for e in command_table_events(run):
        ax_row.plot(_hours(run, e["event_time_s"]), e["row"], "v", ms=7,
                    color=colors.get(e["source"], "k"))
    for src, c in colors.items():
        ax_row.plot([], [], "v", color=c, label=f"{src} burn")
    ax_row.set(ylabel="command-table row")
    ax_row.grid(alpha=0.3)
    _legend(ax_row, loc="upper left")
    ok = np.isfinite(g.event_surface_value)
    ax_s.plot(th[ok], g.event_surface_value[ok], ".", ms=2, color="C0",
              label="primary event S at the estimate (surface: m; time event: t − τ in s)")
    ax_s.axhline(0.0, color="k", lw=0.8)
    ax_s.set(xlabel="time since start [h]", ylabel="event function S", yscale="symlog")
    ax_s.grid(alpha=0.3)
    _legend(ax_s, loc="lower left")
    return _save(fig, path)


PLOTS = {
    "trajectory.png": plot_trajectory,
    "estimation_error.png": plot_estimation_error,
    "altitude.png": plot_altitude,
    "delta_v.png": plot_delta_v,
    "jacobi.png": plot_jacobi,
    "command_table.png": plot_command_table,
}


def make_plots(run, out_dir, scenario_info: dict | None = None) -> list[Path]:
    """Write trajectory, estimation_error, altitude, delta_v and jacobi PNGs into ``out_dir``,
    parameter_error.png when the estimate carries filter parameters (C_SRP, R, μ) and
    descent.png for a run that ended by touchdown.

    Returns the written paths (the first five; a Hill-frame run has no altitude or Jacobi
    plot, a coasting run no ΔV plot; panels without data say so).
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    info = dict(scenario_info or {})
    # the Hill frame has no hovering altitude, dead-band or Jacobi integral; a coast no ΔV
    skip = {"altitude.png", "jacobi.png"} if info.get("body_frame") == "hill" else set()
    if info.get("guidance_mode") == "coast":
        skip.add("delta_v.png")
    if info.get("guidance_mode") != "command_table":
        skip.add("command_table.png")
    paths = [fn(run, out / name, info) for name, fn in PLOTS.items() if name not in skip]
    if set(run.estimates.state_names) & set(info.get("parameter_truth") or {}):
        paths.append(plot_parameter_errors(run, out / "parameter_error.png", info))
    if run.touchdown is not None:
        paths.append(plot_descent(run, out / "descent.png", info))
    return paths
