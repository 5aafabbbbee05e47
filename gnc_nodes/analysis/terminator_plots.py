"""3D plot of a terminator orbit in the asteroid Hill frame (matplotlib, Agg canvas, no pyplot).

Frame: Hill frame of :mod:`gnc_nodes.models.hill` (x̂ from the Sun to the asteroid, so the
Sun lies along −x̂; ẑ the asteroid's orbit normal). Positions in m, drawn in km. The figure
shows the trajectory, the asteroid as a sphere of the given radius at the origin, the orbit
centre offset x0 x̂ (Takahashi 2022 §3.3) and an arrow toward the Sun; plus the three
projections XZ, YZ (the views of Fig. 3.11) and XY.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

DPI = 120
#: Projections beside the 3D view: XZ and YZ (the views of Fig. 3.11), then XY.
PROJECTIONS = ((0, 2), (1, 2), (0, 1))


def plot_terminator_orbit_3d(positions_m, path, body_radius_m=None, offset_m=None,
                             title="Terminator orbit (Hill frame)", label=None, extra=()):
    """Write a PNG of Hill-frame trajectories and return its path.

    positions_m: (k, 3) trajectory [m]; extra: further (positions (k, 3), label) pairs drawn
    on the same axes (e.g. an orbit without the offset correction). body_radius_m: asteroid
    sphere drawn at the origin; offset_m: orbit centre x0 marked on +x̂. path: output file.
    """
    curves = [(np.asarray(positions_m, float), label or "trajectory")]
    curves += [(np.asarray(p, float), lab) for p, lab in extra]
    fig = Figure(figsize=(12.0, 9.0), layout="constrained")
    FigureCanvasAgg(fig)
    grid = fig.add_gridspec(3, 2, width_ratios=[2.2, 1.0])
    ax3 = fig.add_subplot(grid[:, 0], projection="3d")
    span = max(float(np.max(np.abs(p))) for p, _ in curves) / 1e3
    for pos, lab in curves:
        km = pos / 1e3
        ax3.plot(km[:, 0], km[:, 1], km[:, 2], lw=0.7, label=lab)
    if body_radius_m:
        u, v = np.meshgrid(np.linspace(0, 2 * np.pi, 30), np.linspace(0, np.pi, 15))
        rk = body_radius_m / 1e3
        ax3.plot_surface(rk * np.cos(u) * np.sin(v), rk * np.sin(u) * np.sin(v), rk * np.cos(v),
                         color="0.5", alpha=0.6, linewidth=0)
    if offset_m is not None:
        ax3.scatter([offset_m / 1e3], [0.0], [0.0], color="k", marker="x", label="orbit centre x0")
    ax3.quiver(0.0, 0.0, 0.0, -0.6 * span, 0.0, 0.0, color="orange", arrow_length_ratio=0.15)
    ax3.text(-0.65 * span, 0.0, 0.0, "Sun", color="orange")
    ax3.set_xlim(-span, span)
    ax3.set_ylim(-span, span)
    ax3.set_zlim(-span, span)
    ax3.set_box_aspect((1, 1, 1))
    ax3.set_xlabel("x [km] (Sun → asteroid)")
    ax3.set_ylabel("y [km]")
    ax3.set_zlabel("z [km]")
    ax3.set_title(title)
    ax3.legend(loc="upper left", fontsize="small")
    for row, (i, j) in enumerate(PROJECTIONS):
        ax = fig.add_subplot(grid[row, 1])
        for pos, _ in curves:
            ax.plot(pos[:, i] / 1e3, pos[:, j] / 1e3, lw=0.6)
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_xlabel(f"{'xyz'[i]} [km]")
        ax.set_ylabel(f"{'xyz'[j]} [km]")
        ax.grid(alpha=0.3)
    path = Path(path)
    fig.savefig(path, dpi=DPI)
    return path
