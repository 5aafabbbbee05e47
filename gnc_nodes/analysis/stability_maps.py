"""Hovering stability maps over latitude and longitude (Broschart 2006 §4.1, §4.4, §5.3).

    gnc analyze stability-map --scenario FILE [--altitude-m H[,H...] | --radius-m R[,R...]]
                              [--grid DEG | DLAT,DLON] [--set PATH=VALUE] [--out DIR] [--json]

For every cell of a latitude × longitude grid (body-fixed, longitude from +x, latitude from
the x–y plane, notes §0) the hover point is placed on the radial line û(φ, λ) either at a
fixed **radial altitude** h above the outermost surface crossing of that line
(r = (R_s(û) + h) û, the altitude of :func:`gnc_nodes.models.body.radial_altitude`) or at a
fixed **radius** |r| = R. At each point :func:`stability_map` evaluates, in one vectorised
pass of the gravity model (``gravity.evaluate`` with acceleration and Hessian; the ellipsoid
and point mass are vectorised, the polyhedron loops over points internally):

* the eigenvalues β1 ≥ β2 ≥ β3 of ∂²J/∂r² = −diag(ω², ω², 0) − ∂²U/∂r² (Eq. 4.33) and the
  ZVS type, their sign pattern (Table 4.1), with the sign rule of
  :meth:`RotatingBodyDynamics.zvs_signature` (|β| ≤ tol · max|β| is a border, "0");
* the dead-band dimension it needs = the number of negative eigenvalues (design rule of
  §4.2 / §4.4: 0 for +,+,+, 1-D for +,+,−, 2-D for +,−,−, 3-D for −,−,−);
* the distance to the nearest region border, min |β_k| / ω² (the thesis advises against
  hovering near a border, §4.1: a position error there can change the type);
* the ideal daily ΔV = 86400 s · ||a0|| (Eq. 5.37) with a0 = ∇U + ω²(x, y, 0) (Eq. 5.2),
  and, for comparison, the point-mass closed form χ⁻² P(χ, φ) Π (Eq. 5.38).

Area fractions per type weight each cell by its share of the unit sphere of directions
(Δ sin φ of its latitude band / n_lon): on the sphere of directions, not of the surface
area of an irregular body. The default grid is cell-centred (no pole rows).
Pure numpy; the PNG is drawn on a matplotlib Agg canvas (no pyplot state).
"""
from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path
from typing import NamedTuple, Optional

import numpy as np

from gnc_nodes.models import hovering

__all__ = ["ZVS_TYPES", "CATEGORIES", "StabilityMap", "grid_centres", "area_weights",
           "surface_radius", "zvs_codes", "stability_map", "summary", "plot_stability_map",
           "format_table", "main"]

#: ZVS types of Table 4.1; index = dead-band dimension needed (§4.2 / §4.4).
ZVS_TYPES = ("+,+,+", "+,+,-", "+,-,-", "-,-,-")
#: Map categories: the four types, then "border" (an eigenvalue ~0) and "inside" the body.
CATEGORIES = ZVS_TYPES + ("border", "inside")
BORDER, INSIDE = 4, 5

_CATEGORY_TEXT = ("+,+,+: none needed", "+,+,-: 1-D dead-band", "+,-,-: 2-D dead-band",
                  "-,-,-: 3-D dead-band", "border (eigenvalue 0)", "inside the body")
_CATEGORY_COLOURS = ("#9e9ac8", "#1b9e77", "#fdae61", "#d7191c", "#bdbdbd", "#252525")


class StabilityMap(NamedTuple):
    """Maps over a lat/lon grid; arrays are (n_lat, n_lon[, ...]).

    lats (n_lat,), lons (n_lon,) [deg]; positions (.., 3) [m] body-fixed hover points;
    radius, altitude [m] (|r| and radial altitude above the surface, negative inside);
    eigenvalues (.., 3) [1/s²] of ∂²J/∂r², descending; code: index into :data:`CATEGORIES`;
    deadband_dimension: 0-3, −1 on a border or inside the body; border_margin: min|β|/ω² [-];
    acceleration (.., 3) [m/s²] a0 (Eq. 5.2); delta_v_per_day [m/s/day] = 86400 ||a0||
    (Eq. 5.37), NaN inside; delta_v_per_day_point_mass [m/s/day] (Eq. 5.38);
    weights: area weight of each cell (sums to 1); setup: body and level description.
    """

    lats: np.ndarray
    lons: np.ndarray
    positions: np.ndarray
    radius: np.ndarray
    altitude: np.ndarray
    eigenvalues: np.ndarray
    code: np.ndarray
    deadband_dimension: np.ndarray
    border_margin: np.ndarray
    acceleration: np.ndarray
    delta_v_per_day: np.ndarray
    delta_v_per_day_point_mass: np.ndarray
    weights: np.ndarray
    setup: dict

    @property
    def zvs_type(self) -> np.ndarray:
        """(n_lat, n_lon) category names ("+,+,-", ..., "border", "inside")."""
        return np.asarray(CATEGORIES, dtype=object)[self.code]

    def fractions(self) -> dict:
        """Area fraction of every category (keys :data:`CATEGORIES`, values sum to 1)."""
        return {name: float(self.weights[self.code == k].sum())
                for k, name in enumerate(CATEGORIES)}

    def level_text(self) -> str:
        s = self.setup
        if s["level"] == "altitude":
            return f"radial altitude {s['level_m']:g} m"
        return f"radius {s['level_m']:g} m"


def grid_centres(lat_step_deg=5.0, lon_step_deg=None):
    """Cell-centred grid (lats (n_lat,), lons (n_lon,)) [deg]; each step must divide 180 / 360."""
    lon_step_deg = lat_step_deg if lon_step_deg is None else lon_step_deg
    out = []
    for step, span, name in ((lat_step_deg, 180.0, "latitude"), (lon_step_deg, 360.0, "longitude")):
        step = float(step)
        if not 0.0 < step <= span / 2.0:
            raise ValueError(f"{name} step must be in (0, {span / 2:g}] deg, got {step:g}")
        n = int(round(span / step))
        if abs(n * step - span) > 1e-6 * span:
            raise ValueError(f"{name} step {step:g} deg does not divide {span:g} deg")
        out.append(-span / 2.0 + step * (np.arange(n) + 0.5))
    return out[0], out[1]


def area_weights(lats, n_lon):
    """(n_lat, n_lon) share of the unit sphere of each cell: band Δ sin φ between the
    midpoints to the neighbouring latitudes (±90° at the ends), split evenly over longitude."""
    lat = np.radians(np.asarray(lats, float))
    edges = np.concatenate([[-np.pi / 2], 0.5 * (lat[1:] + lat[:-1]), [np.pi / 2]])
    band = np.diff(np.sin(edges))
    w = np.repeat(band[:, None] / n_lon, n_lon, axis=1)
    return w / w.sum()


def _unit_vectors(lats, lons):
    la, lo = np.meshgrid(np.radians(lats), np.radians(lons), indexing="ij")
    return np.stack([np.cos(la) * np.cos(lo), np.cos(la) * np.sin(lo), np.sin(la)], axis=-1)


def surface_radius(shape, u):
    """Radius [m] of the outermost surface crossing along unit directions u (N, 3).

    Ellipsoid: 1/sqrt(ûᵀEû) (Eq. 2.1). Polyhedron: a ray cast inward from outside the
    circumscribing sphere, so the altitude is that of :func:`~gnc_nodes.models.body.radial_altitude`
    (first hit coming down the radial line).
    """
    u = np.asarray(u, float).reshape(-1, 3)
    if hasattr(shape, "semi_axes"):
        return 1.0 / np.sqrt(u ** 2 @ (1.0 / np.asarray(shape.semi_axes, float) ** 2))
    far = 2.0 * float(np.max(np.linalg.norm(shape.vertices, axis=1)))
    ranges, _ = shape.ray_cast(far * u, -u)
    return far - np.asarray(ranges, float)


def zvs_codes(eigenvalues, tol=1e-12):
    """Category code (:data:`CATEGORIES`) and dead-band dimension from descending eigenvalues
    (.., 3): the number of negative eigenvalues, or BORDER / −1 where some |β| ≤ tol·max|β|
    (the rule of :meth:`RotatingBodyDynamics.zvs_signature`)."""
    b = np.asarray(eigenvalues, float)
    scale = tol * np.max(np.abs(b), axis=-1, keepdims=True)
    border = np.any(np.abs(b) <= scale, axis=-1)
    dim = np.sum(b < 0.0, axis=-1)
    return np.where(border, BORDER, dim), np.where(border, -1, dim)


def stability_map(body, *, altitude_m: Optional[float] = None, radius_m: Optional[float] = None,
                  lat_step_deg=5.0, lon_step_deg=None, lats=None, lons=None,
                  tol=1e-12) -> StabilityMap:
    """ZVS type, dead-band dimension and ideal ΔV/day over a lat/lon grid (see module doc).

    body: :class:`gnc_nodes.models.body.SmallBody` (ellipsoid, polyhedron or point mass; the
    point mass's shape is the sphere/ellipsoid it was built with). Give exactly one of
    altitude_m (radial altitude above the surface, > 0) or radius_m (|r|, > 0; cells inside
    the body are marked "inside"). Grid: cell centres of the given steps [deg], or explicit
    ``lats`` / ``lons`` [deg] (e.g. to hit the thesis's hover points exactly).
    """
    if (altitude_m is None) == (radius_m is None):
        raise ValueError("give exactly one of altitude_m (above the surface) or radius_m")
    level = "altitude" if altitude_m is not None else "radius"
    level_m = float(altitude_m if altitude_m is not None else radius_m)
    if not (math.isfinite(level_m) and level_m > 0.0):
        raise ValueError(f"{level} must be a finite number > 0 m, got {level_m:g}")
    if lats is None or lons is None:
        g_lats, g_lons = grid_centres(lat_step_deg, lon_step_deg)
        lats = g_lats if lats is None else lats
        lons = g_lons if lons is None else lons
    lats, lons = np.atleast_1d(np.asarray(lats, float)), np.atleast_1d(np.asarray(lons, float))
    if np.any(np.abs(lats) > 90.0) or not (np.all(np.isfinite(lats)) and np.all(np.isfinite(lons))):
        raise ValueError("latitudes must be finite and within [-90, 90] deg")
    shape = (len(lats), len(lons))
    u = _unit_vectors(lats, lons).reshape(-1, 3)
    r_surf = surface_radius(body.shape, u)
    rn = r_surf + level_m if level == "altitude" else np.full(len(u), level_m)
    pos = rn[:, None] * u

    w = float(body.spin_rate)
    w2 = np.array([w * w, w * w, 0.0])
    _, grad, hess = body.gravity.evaluate(pos, potential=False, acceleration=True, hessian=True)
    a0 = np.asarray(grad, float) + w2 * pos                                  # Eq. 5.2
    hess_j = -np.diag(w2) - np.asarray(hess, float)                          # Eq. 4.33
    vals = np.linalg.eigvalsh(0.5 * (hess_j + np.swapaxes(hess_j, -1, -2)))[:, ::-1]
    code, dim = zvs_codes(vals, tol)
    inside = np.asarray(body.shape.contains(pos), bool).reshape(-1)
    code = np.where(inside, INSIDE, code)
    dim = np.where(inside, -1, dim)
    dv = np.linalg.norm(a0, axis=1) * hovering.SECONDS_PER_DAY               # Eq. 5.37
    dv = np.where(inside, np.nan, dv)
    mu = float(body.gm)
    dv_pm = hovering.ideal_delta_v_per_day(mu, w, pos)                       # Eq. 5.38
    rr = float(hovering.resonance_radius(mu, w))
    setup = dict(body=body.name, model=body.model, gm_m3_s2=mu, spin_rate_rad_s=w,
                 spin_period_s=2.0 * math.pi / w, resonance_radius_m=rr, level=level,
                 level_m=level_m, tol=tol)

    def grid(x, *tail):
        return np.asarray(x).reshape(shape + tail)

    return StabilityMap(lats, lons, grid(pos, 3), grid(rn), grid(rn - r_surf), grid(vals, 3),
                        grid(code), grid(dim), grid(np.min(np.abs(vals), axis=1) / (w * w)),
                        grid(a0, 3), grid(dv), grid(dv_pm), area_weights(lats, len(lons)), setup)


def summary(smap: StabilityMap) -> dict:
    """JSON-ready description: setup, area fractions per category, ΔV/day range and mean."""
    dv = smap.delta_v_per_day
    ok = np.isfinite(dv)
    out = dict(smap.setup, n_lat=len(smap.lats), n_lon=len(smap.lons),
               fractions=smap.fractions(),
               radius_range_m=[float(smap.radius.min()), float(smap.radius.max())],
               border_margin_min_omega2=float(np.min(smap.border_margin[ok]))
               if ok.any() else None)
    if ok.any():
        w = smap.weights[ok]
        out.update(delta_v_per_day_min_m_s=float(dv[ok].min()),
                   delta_v_per_day_max_m_s=float(dv[ok].max()),
                   delta_v_per_day_mean_m_s=float(np.sum(w * dv[ok]) / np.sum(w)))
    return out


def format_table(smap: StabilityMap) -> str:
    """Short text table: fraction of the sphere of directions per ZVS type, ΔV/day range."""
    s = smap.setup
    lines = [f"Hovering stability map, {s['body']} ({s['model']}), {smap.level_text()}, "
             f"R_r = {s['resonance_radius_m']:.1f} m, grid {len(smap.lats)} x {len(smap.lons)}",
             f"  {'ZVS type':<8} {'dead-band':<10} {'fraction':>9}"]
    for k, frac in enumerate(smap.fractions().values()):
        if k < BORDER:
            lines.append(f"  {CATEGORIES[k]:<8} {f'{k}-D' if k else 'none':<10} {100 * frac:8.2f} %")
        elif frac > 0.0:
            lines.append(f"  {CATEGORIES[k]:<19} {100 * frac:8.2f} %")
    d = summary(smap)
    if "delta_v_per_day_min_m_s" in d:
        lines.append(f"  ideal dV/day (Eq. 5.37): min {d['delta_v_per_day_min_m_s']:.4g}, max "
                     f"{d['delta_v_per_day_max_m_s']:.4g}, area mean "
                     f"{d['delta_v_per_day_mean_m_s']:.4g} m/s/day")
        lines.append(f"  closest to a region border: min |beta|/omega^2 = "
                     f"{d['border_margin_min_omega2']:.3g}")
    return "\n".join(lines)


def plot_stability_map(smap: StabilityMap, path, title=None, marks=()) -> Path:
    """PNG with two panels: the ZVS type / dead-band dimension (categorical, legend with the
    area fraction of each type) and the ideal ΔV/day (colour map, type borders drawn black).
    marks: (lat_deg, lon_deg, label) points to mark on both panels (e.g. the hover point)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.colors import BoundaryNorm, ListedColormap
    from matplotlib.figure import Figure
    from matplotlib.patches import Patch

    path = Path(path)
    fig = Figure(figsize=(9.5, 8.6), layout="constrained")
    FigureCanvasAgg(fig)
    ax_t, ax_v = fig.subplots(2, 1)
    lons, lats = smap.lons, smap.lats
    cmap = ListedColormap(_CATEGORY_COLOURS)
    norm = BoundaryNorm(np.arange(len(CATEGORIES) + 1) - 0.5, cmap.N)
    ax_t.pcolormesh(lons, lats, smap.code, cmap=cmap, norm=norm, shading="nearest")
    fr = smap.fractions()
    handles = [Patch(facecolor=_CATEGORY_COLOURS[k], edgecolor="k", linewidth=0.5,
                     label=f"{_CATEGORY_TEXT[k]} ({100 * fr[name]:.1f} %)")
               for k, name in enumerate(CATEGORIES) if fr[name] > 0.0 or k in (1, 2)]
    for lat, lon, label in marks:
        handles += ax_t.plot(lon, lat, "*", color="white", mec="k", ms=12, label=label)
        ax_v.plot(lon, lat, "*", color="white", mec="k", ms=12)
    ax_t.legend(handles=handles, loc="upper center", bbox_to_anchor=(0.5, -0.07), ncol=3,
                fontsize=8, title="ZVS type (eigenvalues of d²J/dr², Eq. 4.33, Table 4.1) and "
                "area fraction", title_fontsize=8)
    ax_t.set_title("ZVS type and dead-band dimension needed", fontsize=10)

    dv = np.ma.masked_invalid(smap.delta_v_per_day)
    mesh = ax_v.pcolormesh(lons, lats, dv, cmap="viridis", shading="nearest")
    fig.colorbar(mesh, ax=ax_v, location="bottom", shrink=0.6, aspect=40,
                 label="ideal ΔV [m/s per day] (Eq. 5.37)")
    if len(lats) > 1 and len(lons) > 1 and len(np.unique(smap.code)) > 1:
        ax_v.contour(lons, lats, smap.code.astype(float), levels=np.arange(len(CATEGORIES)) + 0.5,
                     colors="k", linewidths=0.8)
    ax_v.set_title("ideal hovering ΔV per day, 86400 s · ||a0|| (black: ZVS type borders)",
                   fontsize=10)
    for ax in (ax_t, ax_v):
        ax.set_ylabel("latitude [deg]")
        ax.set_xlim(min(-180.0, lons.min()), max(180.0, lons.max()))
        ax.set_ylim(-90.0, 90.0)
        ax.set_xticks(np.arange(-180, 181, 45))
        ax.set_yticks(np.arange(-90, 91, 30))
    ax_v.set_xlabel("longitude [deg] (from +x toward +y)")
    s = smap.setup
    fig.suptitle(title or (f"Hovering stability map: {s['body']} ({s['model']}), "
                           f"{smap.level_text()}; R_r = {s['resonance_radius_m']:.0f} m, "
                           f"spin {s['spin_period_s'] / 3600.0:.3f} h"), fontsize=11)
    fig.savefig(path, dpi=110)
    return path


# ----------------------------------------------------------------------------------- command
def _positive_list(text):
    try:
        vals = [float(x) for x in text.replace(" ", "").split(",") if x]
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected metres, e.g. 100 or 50,100,200; got {text!r}") \
            from None
    if not vals or not all(math.isfinite(v) and v > 0.0 for v in vals):
        raise argparse.ArgumentTypeError(f"values must be finite and > 0 m, got {text!r}")
    return vals


def _grid(text):
    try:
        steps = [float(x) for x in text.replace(" ", "").split(",")]
    except ValueError:
        steps = []
    if len(steps) not in (1, 2):
        raise argparse.ArgumentTypeError(f"expected DEG or DLAT,DLON in degrees, got {text!r}")
    try:
        grid_centres(*steps)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None
    return steps


def build_parser(prog="gnc analyze stability-map"):
    p = argparse.ArgumentParser(prog=prog, description="Maps of ZVS type, dead-band dimension "
                                "and ideal hovering ΔV/day over latitude and longitude "
                                "(Broschart 2006 Table 4.1, Eqs. 4.33, 5.37)")
    p.add_argument("--scenario", required=True, metavar="FILE",
                   help="scenario YAML; its body block defines the small body")
    level = p.add_mutually_exclusive_group()
    level.add_argument("--altitude-m", type=_positive_list, default=None, metavar="H[,H...]",
                       help="radial altitude(s) above the surface [m] (default: that of the "
                            "scenario's hover point); one map per value")
    level.add_argument("--radius-m", type=_positive_list, default=None, metavar="R[,R...]",
                       help="fixed radius |r| [m] instead of an altitude; one map per value")
    p.add_argument("--grid", type=_grid, default=[5.0], metavar="DEG|DLAT,DLON",
                   help="cell size in degrees (must divide 180 and 360; default 5)")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="PATH=VALUE",
                   help="override a scenario value, e.g. body.density_kg_m3=2000; repeatable")
    p.add_argument("--out", default="bags/stability_map", metavar="DIR", help="output folder")
    p.add_argument("--json", action="store_true", help="print the summaries as JSON")
    return p


def main(argv=None) -> int:
    """``gnc analyze stability-map``; returns the exit code (2 on input errors)."""
    from gnc_nodes.models.body import make_body, radial_altitude
    from gnc_nodes.scenario import ScenarioError, body_parameters, load_scenario

    prog = "gnc analyze stability-map"
    args = build_parser(prog).parse_args(argv)
    try:
        scenario, base = load_scenario(args.scenario, args.overrides)
        bp = body_parameters(scenario, base)
        body = make_body(bp["body.model"], **{k.split(".", 1)[1]: v for k, v in bp.items()
                                             if k != "body.model"})
        hover = np.asarray(scenario.nodes.guidance.hover_point_m, float)
        if args.radius_m is not None:
            levels = [("radius", r) for r in args.radius_m]
        elif args.altitude_m is not None:
            levels = [("altitude", h) for h in args.altitude_m]
        else:
            h0 = float(np.asarray(radial_altitude(body, hover)).reshape(-1)[0])
            if not h0 > 0.0:
                raise ValueError("the scenario's hover point has no radial altitude above the "
                                 "surface; give --altitude-m or --radius-m")
            levels = [("altitude", round(h0, 1))]
        maps = [stability_map(body, lat_step_deg=args.grid[0], lon_step_deg=args.grid[-1],
                              **{f"{kind}_m": v}) for kind, v in levels]
    except (ScenarioError, ValueError, FileNotFoundError) as exc:
        print(f"{prog}: {exc}", file=sys.stderr)
        return 2
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    hn = float(np.linalg.norm(hover))
    mark = [(math.degrees(math.asin(hover[2] / hn)), math.degrees(math.atan2(hover[1], hover[0])),
             "scenario hover point (lat, lon)")]
    report, tables = [], []
    for smap in maps:
        tag = f"{smap.setup['level']}_{smap.setup['level_m']:g}m"
        png = plot_stability_map(smap, out / f"stability_map_{tag}.png", marks=mark)
        entry = dict(summary(smap), png=str(png), scenario=str(args.scenario))
        report.append(entry)
        tables.append(format_table(smap) + f"\n  -> {png}")
    (out / "stability_map.json").write_text(json.dumps(report, indent=2))
    (out / "stability_map.txt").write_text("\n\n".join(tables) + "\n")
    print(json.dumps(report, indent=2) if args.json else "\n\n".join(tables))
    return 0


if __name__ == "__main__":
    sys.exit(main())
