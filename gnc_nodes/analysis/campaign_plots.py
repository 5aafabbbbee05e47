"""PNG plots of one offline onboard campaign (Takahashi 2022 Figs. 6.7-6.15 style; issue #6 item 8).

Input: a :class:`gnc_nodes.experiments.onboard_campaign.CampaignResult`. Hill frame, km and
days. Each function writes one file and returns its path.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.patches import Circle

from .plots import _fig, _save

__all__ = ["plot_campaign_trajectory", "plot_campaign_errors", "plot_command_timeline",
           "make_campaign_plots"]

DAY_S = 86400.0
_MANEUVER_MARKERS = {"approach": "s", "hover": "o", "transfer": "^", "correction": "D", "toi": "*",
                     "policy": "v"}
_SOURCE_COLOURS = {"primary": "tab:blue", "alternative": "tab:cyan", "backup": "tab:orange",
                   "contingency": "tab:red"}


def plot_campaign_trajectory(res, path, title="") -> Path:
    """True trajectory (x-y and x-z, km) with a marker per burn (shape: manoeuvre, colour:
    trigger), the body's mean radius as a circle, the Sun toward −x."""
    fig = _fig(13.0, 6.0)
    axes = fig.subplots(1, 2)
    r = res.true_position_m / 1e3
    radius_km = res.config.true_radius_m / 1e3
    for ax, (i, j) in zip(axes, ((0, 1), (0, 2))):
        ax.plot(r[:, i], r[:, j], color="0.3", lw=0.8, label="truth")
        seen = set()
        for b in res.burns:
            if b.true_state is None:
                continue
            key = (b.maneuver, b.source)
            ax.plot(b.true_state[i] / 1e3, b.true_state[j] / 1e3, ls="none",
                    marker=_MANEUVER_MARKERS.get(b.maneuver, "x"),
                    color=_SOURCE_COLOURS.get(b.source, "k"), ms=6,
                    label=None if key in seen else f"{b.maneuver} ({b.source})")
            seen.add(key)
        ax.add_patch(Circle((0.0, 0.0), radius_km, color="0.6", alpha=0.6))
        ax.set_xlabel(f"{'xyz'[i]} [km] (Sun at −x)")
        ax.set_ylabel(f"{'xyz'[j]} [km]")
        ax.set_aspect("equal", adjustable="datalim")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7, loc="best")
    fig.suptitle(title or "Hill-frame trajectory with burns")
    return _save(fig, Path(path))


def _zoom(ax, t, err, three_sigma):
    """Linear y-limits on the last 80 % of the run (the prior's large start would flatten the
    converged part); the start stays drawn, clipped."""
    tail = t >= t[0] + 0.2 * (t[-1] - t[0])
    if tail.sum() >= 2:
        top = 1.2 * max(float(np.max(three_sigma[tail])), float(np.max(np.abs(err[tail]))), 1e-12)
        ax.set_ylim(-top, top)


def plot_campaign_errors(res, path, title="") -> Path:
    """Filter errors with ±3σ: position x, y, z [m] and C_SRP − 1, (R̂ − R)/R, (μ̂ − μ)/μ [%],
    linear, zoomed on the last 80 % of the run."""
    fig = _fig(13.0, 9.0)
    axes = fig.subplots(3, 2, sharex=True)
    t = res.image_times_s / DAY_S
    for k in range(3):
        ax = axes[k, 0]
        ax.plot(t, res.position_error_m[:, k], lw=0.8, label="error")
        s = 3.0 * res.position_sigma_m[:, k]
        ax.fill_between(t, -s, s, color="tab:blue", alpha=0.15, label="±3σ")
        ax.set_ylabel(f"{'xyz'[k]} error [m]")
        _zoom(ax, t, res.position_error_m[:, k], s)
        ax.grid(alpha=0.3)
    names = ("C_SRP − 1 [%]", "(R̂ − R)/R [%]", "(μ̂ − μ)/μ [%]")
    for k in range(3):
        ax = axes[k, 1]
        ax.plot(t, 100 * res.param_errors[:, k], lw=0.8, color="tab:green", label="error")
        s = 300.0 * res.param_sigmas[:, k]
        ax.fill_between(t, -s, s, color="tab:green", alpha=0.15, label="±3σ")
        ax.set_ylabel(names[k])
        _zoom(ax, t, 100 * res.param_errors[:, k], s)
        ax.grid(alpha=0.3)
    for b in res.burns:
        for ax in axes.ravel():
            ax.axvline(b.time_s / DAY_S, color="0.7", lw=0.4)
    axes[0, 0].legend(fontsize=8)
    axes[2, 0].set_xlabel("time [days] (grey: burns)")
    axes[2, 1].set_xlabel("time [days] (grey: burns)")
    fig.suptitle(title or "Onboard filter errors with ±3σ")
    return _save(fig, Path(path))


def plot_command_timeline(res, path, title="") -> Path:
    """Command-table timeline: row (1-based) of each burn against time, marker = trigger,
    and |ΔV| of each burn [mm/s] below."""
    fig = _fig(13.0, 6.5)
    ax_row, ax_dv = fig.subplots(2, 1, sharex=True, height_ratios=(2, 1))
    t = np.array([b.time_s for b in res.burns]) / DAY_S
    rows = np.array([b.row_index + 1 for b in res.burns])
    dv = np.array([np.linalg.norm(b.dv_executed_m_s) for b in res.burns]) * 1e3
    if len(t):
        ax_row.step(t, rows, where="post", color="0.5", lw=0.8)
    for source, colour in _SOURCE_COLOURS.items():
        sel = np.array([b.source == source for b in res.burns], bool)
        if sel.any():
            ax_row.plot(t[sel], rows[sel], ls="none", marker="o", ms=4, color=colour, label=source)
            ax_dv.bar(t[sel], dv[sel], width=0.3, color=colour)
    ax_row.set_ylabel("command-table row")
    ax_row.grid(alpha=0.3)
    ax_row.legend(fontsize=8, title="trigger")
    ax_dv.set_ylabel("|ΔV| [mm/s]")
    ax_dv.set_xlabel("time [days]")
    ax_dv.grid(alpha=0.3)
    status = "completed" if res.completed else f"not completed ({res.failure})"
    fig.suptitle(title or f"Command table: {len(res.burns)} burns, total ΔV "
                          f"{res.total_dv_m_s:.3f} m/s, {status}")
    return _save(fig, Path(path))


def make_campaign_plots(res, out_dir, prefix="campaign") -> list[Path]:
    """The three plots into out_dir as <prefix>_trajectory/_errors/_timeline.png."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    return [plot_campaign_trajectory(res, out / f"{prefix}_trajectory.png"),
            plot_campaign_errors(res, out / f"{prefix}_errors.png"),
            plot_command_timeline(res, out / f"{prefix}_timeline.png")]
