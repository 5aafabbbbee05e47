"""Event-driven command tables for hovering and transfers (Takahashi 2022 §6.1.1, Tabs. 6.5/6.6).

Notes ``takahashi_2022_autonomous_exploration.md`` §4.2 and §5.5. A ground-uploaded table of
rows, each: an **event** that triggers the burn, a **manoeuvre** designed on board when it
fires, and a number of **repetitions** before the next row is read.

Events (a row has a primary ``event``, optionally an ``alternative`` that fires if it comes
first (Tab. 6.6 rows 10-12: "|r| − 3R = 0 or t = t_prev + Δt_prev") and a ``backup`` surface
used only when neither is crossed on the prediction (Tab. 6.5 rows 10/13/16 discussion,
Fig. 6.11):

* ``time``: t = t_prev + Δt, Δt in seconds or ``"previous_transfer"`` (the previous
  manoeuvre's transfer time, Tab. 6.6 rows 13-15);
* ``plane``: S_fixed = n̂·(r − r_ref) (Eq. 6.1); ``coordinate``: the same with n̂ = ±x̂, ŷ, ẑ
  (x = const, z = const);
* ``sphere``: |r − c| = ρ, S = ρ − |r − c| when ``inward`` (Tab. 6.6's |r| − 3R = 0 safety
  event fires on the way in), |r − c| − ρ otherwise;
* ``acceleration_plane``: S_acc = â_acc(r_ref)·(r − r_ref) (Eq. 6.2);
* ``transfer_plane``: S_transfer(r; r_a, r_b) = â_acc(r_a)·(I − d dᵀ/|d|²)·(r − r_a),
  d = r_a − r_b (Eq. 6.3).

A surface event fires **only on a − → + sign change** of S along the predicted trajectory
(§6.1.1); + → − crossings are ignored. â_acc(r) is the guidance model's acceleration at rest
at r (:meth:`HillFrameDynamics.acceleration` with zero velocity: SRP + gravity, plus the
small tide/centrifugal terms the thesis's "SRP and gravity" leaves out), at the prediction
time.

**Contingency** (§6.2.2, notes §3.3): when no event is found on the prediction within the
horizon (typically the surface was already crossed between two updates because of a μ error),
the burn is planned right after the update, ``contingency_delay_s`` later (2.5 δt = 75 min).

Manoeuvres: ``hover`` (transfer back to a point over a duration), ``transfer`` and
``correction`` (to a point, or to the terminator-orbit insertion point ``"terminator_orbit"``),
``approach`` (the E1 rule, Eq. 6.6: on repetition i of N, target x_{i+1} = x_i + (x_goal −
x_i)/(N − i + 1) on the x-axis), ``toi`` (terminator orbit insertion: match the designed orbit
velocity), ``policy`` (an external decision policy, e.g. the RL hopping of Tab. 6.6, picks the
target and transfer time at each step). Transfers are designed by :func:`gnc_nodes.flight.tpbvp.solve_tpbvp` on the
guidance dynamics from the predicted state at the event.

SI units (m, s) in the Hill frame of :mod:`gnc_nodes.models.hill`.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Annotated, Callable, Literal, Optional, Union

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator
from scipy.optimize import brentq

from gnc_nodes.flight.tpbvp import TransferSolution, solve_tpbvp
from gnc_nodes.flight.tpbvp_hover import burn_in_frame, finite_burn

__all__ = ["TimeEvent", "PlaneEvent", "CoordinateEvent", "SphereEvent",
           "AccelerationPlaneEvent", "TransferPlaneEvent", "HoverManeuver", "TransferManeuver",
           "CorrectionManeuver", "ApproachManeuver", "TerminatorOrbitInsertion", "PolicyManeuver",
           "CommandRow",
           "CommandTable", "CommandTableError", "load_command_table", "approach_target_x",
           "EventPrediction", "BurnCommand", "CommandTableExecutor",
           "TableFrameStatus", "CommandTableGuidance",
           "DEFAULT_CONTINGENCY_DELAY_S", "DEFAULT_DELTA_T_S", "BURN_FRAME_MARGIN_S",
           "DESIGN_IMAGE_LABEL", "ARC_EPOCH_IMAGE_LABEL", "POST_BURN_IMAGE_LABEL",
           "burn_image_schedule", "lock_due"]

#: δt = 30 min, the thesis's measurement-processing margin (§6.1.2).
DEFAULT_DELTA_T_S = 1800.0
#: A burn fitted to its frame ends this long before the frame end [s] (≫ the 1-ms execution
#: timing error of truth_sim, so the executed burn and its ΔV-meter reading stay in the frame).
BURN_FRAME_MARGIN_S = 1.0
#: 2.5 δt (§6.1.2, §6.2.2).
DEFAULT_CONTINGENCY_DELAY_S = 2.5 * DEFAULT_DELTA_T_S

#: Labels of the three images taken around a locked burn at τ (§6.1.2): the burn is designed
#: from the image at τ − 2δt, the next design's smoother arc starts at τ − δt, and τ + δt is the
#: first image after the burn.
DESIGN_IMAGE_LABEL, ARC_EPOCH_IMAGE_LABEL, POST_BURN_IMAGE_LABEL = "tau-2dt", "tau-dt", "tau+dt"
#: Slack of the lock comparison [s], so that an event exactly at the window's edge locks
#: whatever the rounding of the times.
LOCK_TOLERANCE_S = 1e-6


def burn_image_schedule(tau_s, delta_t_s):
    """[(time [s], label)] of the images around a burn at τ [s]: τ − 2δt, τ − δt, τ + δt."""
    return [(tau_s - 2.0 * delta_t_s, DESIGN_IMAGE_LABEL),
            (tau_s - delta_t_s, ARC_EPOCH_IMAGE_LABEL),
            (tau_s + delta_t_s, POST_BURN_IMAGE_LABEL)]


def lock_due(tau_s, t_s, lock_window_s):
    """The thesis's lock rule (§6.1.2): at an estimate of time t [s] the predicted event τ [s] is
    fixed for good once τ − t ≤ the lock window [s]. The thesis's window is Δt_image + 2δt: the
    design image τ − 2δt would otherwise come before the next routine image."""
    return tau_s - t_s <= lock_window_s + LOCK_TOLERANCE_S


Vec3 = Annotated[list[float], Field(min_length=3, max_length=3)]
Finite = Annotated[float, Field(allow_inf_nan=False)]
Positive = Annotated[float, Field(gt=0, allow_inf_nan=False)]


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


def _nonzero(v):
    if not np.all(np.isfinite(v)) or np.linalg.norm(v) == 0.0:
        raise ValueError("must be a finite non-zero vector")
    return v


# ----------------------------------------------------------------------------- events
class TimeEvent(_Strict):
    """t = t_prev + Δt: ``after_previous_burn_s`` [s] or "previous_transfer" (Δt_prev)."""

    type: Literal["time"]
    after_previous_burn_s: Union[Annotated[float, Field(ge=0, allow_inf_nan=False)],
                                 Literal["previous_transfer"]]


class PlaneEvent(_Strict):
    """S_fixed(r; n̂, r_ref) = n̂·(r − r_ref) (Eq. 6.1); ``normal`` is normalised."""

    type: Literal["plane"]
    normal: Vec3
    point_m: Vec3

    _check_normal = field_validator("normal")(_nonzero)


class CoordinateEvent(_Strict):
    """x, y or z = value_m: S = ±(r_axis − value_m), − → + when it increases (``increasing``)."""

    type: Literal["coordinate"]
    axis: Literal["x", "y", "z"]
    value_m: Finite
    increasing: bool = True


class SphereEvent(_Strict):
    """|r − center| = radius: S = radius − |r − c| if ``inward`` (fires coming in), else −that."""

    type: Literal["sphere"]
    radius_m: Positive
    center_m: Vec3 = [0.0, 0.0, 0.0]
    inward: bool = True


class AccelerationPlaneEvent(_Strict):
    """S_acc(r; r_ref) = â_acc(r_ref)·(r − r_ref) (Eq. 6.2): the hover plane through point_m."""

    type: Literal["acceleration_plane"]
    point_m: Vec3


class TransferPlaneEvent(_Strict):
    """S_transfer(r; r_a, r_b) of Eq. 6.3: the plane through both points, normal closest to â_acc(r_a)."""

    type: Literal["transfer_plane"]
    from_m: Vec3
    to_m: Vec3

    @model_validator(mode="after")
    def _distinct(self):
        if np.linalg.norm(np.subtract(self.from_m, self.to_m)) == 0.0:
            raise ValueError("transfer plane needs from_m != to_m")
        return self


Event = Annotated[Union[TimeEvent, PlaneEvent, CoordinateEvent, SphereEvent,
                        AccelerationPlaneEvent, TransferPlaneEvent], Field(discriminator="type")]
SurfaceEvent = Annotated[Union[PlaneEvent, CoordinateEvent, SphereEvent, AccelerationPlaneEvent,
                               TransferPlaneEvent], Field(discriminator="type")]


# ----------------------------------------------------------------------------- manoeuvres
class HoverManeuver(_Strict):
    """Transfer back to ``point_m`` in ``duration_s`` (fixed-point hovering, §6.1.1)."""

    type: Literal["hover"]
    point_m: Vec3
    duration_s: Positive


class TransferManeuver(_Strict):
    """Transfer to ``target_m`` (or the terminator-orbit insertion point) in ``duration_s``."""

    type: Literal["transfer"]
    target_m: Union[Vec3, Literal["terminator_orbit"]]
    duration_s: Positive


class CorrectionManeuver(_Strict):
    """A correction burn: a transfer re-targeted from the current estimate (Tab. 6.5 row 18)."""

    type: Literal["correction"]
    target_m: Union[Vec3, Literal["terminator_orbit"]]
    duration_s: Positive


class ApproachManeuver(_Strict):
    """E1 rule (Eq. 6.6): on repetition i of N = the row's repetitions, target
    [x_i + (goal_x_m − x_i)/(N − i + 1), 0, 0] in ``duration_s``, x_i the position at the burn."""

    type: Literal["approach"]
    goal_x_m: Finite
    duration_s: Positive


class TerminatorOrbitInsertion(_Strict):
    """TOI: ΔV to the designed terminator-orbit velocity at the current position (§6.2.3)."""

    type: Literal["toi"]


class PolicyManeuver(_Strict):
    """A decision policy picks each transfer (Tab. 6.6 rows 10-12, the RL campaigns).

    ``policy`` names a callable given to the executor, policy(t, x) -> (target_m (3,),
    duration_s, finished); the row's repetitions are the step limit (Tab. 6.6: ≤ 200) and the
    row also ends after a step the policy marks ``finished`` (its terminal state).
    """

    type: Literal["policy"]
    policy: Annotated[str, Field(min_length=1)]


Maneuver = Annotated[Union[HoverManeuver, TransferManeuver, CorrectionManeuver, ApproachManeuver,
                           TerminatorOrbitInsertion, PolicyManeuver], Field(discriminator="type")]


class CommandRow(_Strict):
    """One row of Tab. 6.5 / 6.6: event (+ alternative, backup), manoeuvre, repetitions."""

    event: Event
    alternative: Optional[Event] = None
    backup: Optional[SurfaceEvent] = None
    maneuver: Maneuver
    repetitions: Annotated[int, Field(ge=1)] = 1
    note: str = ""

    @property
    def time_only(self):
        """True when only time triggers can fire this row: its burn time does not depend on the
        estimate, so a prediction need not be repeated as the estimate improves."""
        return self.backup is None and all(isinstance(ev, TimeEvent)
                                           for ev in (self.event, self.alternative) if ev is not None)


class CommandTable(_Strict):
    """An ordered, validated command table (rows read top to bottom)."""

    rows: Annotated[list[CommandRow], Field(min_length=1)]

    @model_validator(mode="after")
    def _cross_row_rules(self):
        problems = []
        for i, row in enumerate(self.rows):
            for name in ("event", "alternative"):
                ev = getattr(row, name)
                if isinstance(ev, TimeEvent) and ev.after_previous_burn_s == "previous_transfer":
                    prev = self.rows[i - 1].maneuver if i > 0 else None
                    if prev is None or isinstance(prev, TerminatorOrbitInsertion):
                        problems.append(f"rows.{i}.{name}.after_previous_burn_s: "
                                        "'previous_transfer' needs a previous row whose "
                                        "manoeuvre is a transfer with a duration")
        if problems:
            raise ValueError("; ".join(problems))
        return self

    @property
    def needs_toi_designer(self):
        """True when a row inserts into, or transfers to, the terminator orbit."""
        return any(isinstance(r.maneuver, TerminatorOrbitInsertion)
                   or getattr(r.maneuver, "target_m", None) == "terminator_orbit"
                   for r in self.rows)


class CommandTableError(ValueError):
    """An invalid command table: ``problems`` lists 'path: message' strings."""

    def __init__(self, source, problems):
        self.problems = problems
        super().__init__(f"invalid command table {source}:\n  " + "\n  ".join(problems))


def load_command_table(data, source="<table>"):
    """Validate a table given as plain data ({"rows": [...]} or a list of rows).

    Raises :class:`CommandTableError` listing every problem with its path, e.g.
    ``rows.2.event.normal: Value error, must be a finite non-zero vector``.
    """
    if isinstance(data, list):
        data = {"rows": data}
    try:
        return CommandTable.model_validate(data)
    except ValidationError as exc:
        problems = []
        for err in exc.errors():
            loc = ".".join(str(p) for p in err["loc"])
            msg = err["msg"]
            problems.append(f"{loc}: {msg}" if loc else msg)
        raise CommandTableError(source, problems) from None


def approach_target_x(x_i_m, goal_x_m, n_burns, i):
    """Eq. 6.6: x_{i+1} = x_i + (x_goal − x_i)/(N − i + 1), i = 1..N (the last burn aims at x_goal)."""
    if not 1 <= i <= n_burns:
        raise ValueError(f"approach burn index {i} outside 1..{n_burns}")
    if i == n_burns:
        return float(goal_x_m)      # exactly x_goal (x + (g − x) can differ from g by an ulp)
    return x_i_m + (goal_x_m - x_i_m) / (n_burns - i + 1)


# ----------------------------------------------------------------------------- executor
@dataclass
class EventPrediction:
    """Next burn found on the predicted trajectory.

    time_s, state (6,) the predicted pre-burn state; source "primary", "alternative",
    "backup" or "contingency"; row_index (0-based) and repetition (1-based) it belongs to;
    late: a time trigger already in the past (burn at the update time).
    """

    time_s: float
    state: np.ndarray
    source: str
    row_index: int
    repetition: int
    late: bool = False


@dataclass
class BurnCommand:
    """Designed burn: time_s, delta_v_m_s (3,), target_m (3,) or None (TOI), arrival_time_s
    (None for TOI), the prediction's row/repetition/source, maneuver type, and the TPBVP
    :class:`TransferSolution` (None for TOI)."""

    time_s: float
    delta_v_m_s: np.ndarray
    target_m: Optional[np.ndarray]
    arrival_time_s: Optional[float]
    row_index: int
    repetition: int
    source: str
    maneuver: str
    solution: Optional[TransferSolution]


class CommandTableExecutor:
    """Walks a :class:`CommandTable`: predicts the next event, designs the burn, advances.

    table: :class:`CommandTable` (or plain data for :func:`load_command_table`);
    guidance_dynamics: the model the TPBVP and â_acc use (:class:`HillFrameDynamics`);
    predictor(x (6,), t0, t1) -> x (6,): propagates the estimate (default: the guidance
    dynamics' ``propagate``; pass the filter's model for the thesis's split); last_burn_time_s:
    t_prev at the start; last_transfer_duration_s: Δt_prev at the start; horizon_s: how far the
    prediction looks for surface crossings (time triggers are always honoured); sample_step_s: the grid on which sign changes are sought (a
    − → + → − pair inside one step is missed), each bracket refined by Brent's method to
    time_tol_s; contingency_delay_s (2.5 δt); toi_designer(t, x) -> (r_TO (3,), v_TO (3,)) for
    terminator-orbit rows; policies: name -> policy(t, x) -> (target (3,), duration_s,
    finished) for ``policy`` rows; tpbvp_options: keyword arguments of :func:`solve_tpbvp`.
    """

    def __init__(self, table, guidance_dynamics, predictor=None, *, last_burn_time_s=None,
                 last_transfer_duration_s=None, horizon_s=10 * 86400.0, sample_step_s=3600.0,
                 time_tol_s=1e-3, contingency_delay_s=DEFAULT_CONTINGENCY_DELAY_S,
                 toi_designer: Optional[Callable] = None, policies=None, tpbvp_options=None):
        self.table = table if isinstance(table, CommandTable) else load_command_table(table)
        if self.table.needs_toi_designer and toi_designer is None:
            raise ValueError("the table has terminator-orbit rows: pass toi_designer(t, x) -> (r, v)")
        self.policies = dict(policies or {})
        missing = sorted({r.maneuver.policy for r in self.table.rows
                          if isinstance(r.maneuver, PolicyManeuver)} - set(self.policies))
        if missing:
            raise ValueError(f"the table uses policies {missing}: pass them in policies=")
        self.dynamics = guidance_dynamics
        self.predictor = predictor if predictor is not None else guidance_dynamics.propagate
        self.last_burn_time_s = last_burn_time_s
        self.last_transfer_duration_s = last_transfer_duration_s
        self.horizon_s = float(horizon_s)
        self.sample_step_s = float(sample_step_s)
        self.time_tol_s = float(time_tol_s)
        self.contingency_delay_s = float(contingency_delay_s)
        self.toi_designer = toi_designer
        self.tpbvp_options = dict(tpbvp_options or {})
        self.row_index = 0
        self.repetitions_done = 0
        self.history: list[BurnCommand] = []

    # ------------------------------------------------------------------ table state
    @property
    def done(self):
        """True once every row has been executed its number of times."""
        return self.row_index >= len(self.table.rows)

    @property
    def current_row(self):
        return None if self.done else self.table.rows[self.row_index]

    @property
    def repetition(self):
        """1-based repetition of the current row that the next burn will be."""
        return self.repetitions_done + 1

    # ------------------------------------------------------------------ surfaces
    def acceleration_direction(self, t_s, r_m):
        """â_acc(r): unit guidance-model acceleration at rest at r (Eqs. 6.2-6.3)."""
        state = np.concatenate([np.asarray(r_m, float), np.zeros(3)]).reshape(1, 6)
        acc = self.dynamics.acceleration(t_s, state)[0]
        norm = np.linalg.norm(acc)
        if norm == 0.0:
            raise ValueError(f"no acceleration at {list(r_m)} to orient the event plane")
        return acc / norm

    def surface_function(self, event, t_s):
        """S(r) of a surface event (callable on a (3,) position) with â_acc taken at t_s."""
        if isinstance(event, PlaneEvent):
            n = np.asarray(event.normal, float)
            n /= np.linalg.norm(n)
            p = np.asarray(event.point_m, float)
            return lambda r: float(n @ (r - p))
        if isinstance(event, CoordinateEvent):
            k, sign = "xyz".index(event.axis), 1.0 if event.increasing else -1.0
            return lambda r: sign * (float(r[k]) - event.value_m)
        if isinstance(event, SphereEvent):
            c, rho = np.asarray(event.center_m, float), event.radius_m
            sign = 1.0 if event.inward else -1.0
            return lambda r: sign * (rho - float(np.linalg.norm(r - c)))
        if isinstance(event, AccelerationPlaneEvent):
            p = np.asarray(event.point_m, float)
            n = self.acceleration_direction(t_s, p)
            return lambda r: float(n @ (r - p))
        if isinstance(event, TransferPlaneEvent):
            ra, rb = np.asarray(event.from_m, float), np.asarray(event.to_m, float)
            d = ra - rb
            n = self.acceleration_direction(t_s, ra)
            n = n - d * (d @ n) / (d @ d)
            if np.linalg.norm(n) < 1e-9:
                raise ValueError("transfer plane is degenerate: â_acc(r_a) is along r_a − r_b")
            return lambda r: float(n @ (r - ra))
        raise TypeError(f"not a surface event: {event!r}")

    def _time_event_epoch(self, event):
        if self.last_burn_time_s is None:
            raise ValueError("a time event needs last_burn_time_s (t_prev)")
        if event.after_previous_burn_s == "previous_transfer":
            if self.last_transfer_duration_s is None:
                raise ValueError("'previous_transfer' time event but no previous transfer duration")
            return self.last_burn_time_s + self.last_transfer_duration_s
        return self.last_burn_time_s + float(event.after_previous_burn_s)

    def event_value(self, t_s, state):
        """The current row's primary event function at the estimate (t_s, state (6,)):
        S(r) [m] for a surface, t − τ [s] for a time event; NaN when the table is done."""
        if self.done:
            return float("nan")
        ev = self.current_row.event
        if isinstance(ev, TimeEvent):
            return float(t_s) - self._time_event_epoch(ev)
        return self.surface_function(ev, t_s)(np.asarray(state, float)[:3])

    # ------------------------------------------------------------------ prediction
    def predict(self, t_s, state):
        """Next event of the current row from the estimate (t_s, state (6,)); None when done.

        No side effect on the table: call :meth:`execute` with the result when the burn is
        committed (e.g. at the thesis's lock time).
        """
        if self.done:
            return None
        row = self.current_row
        x0 = np.asarray(state, float).reshape(6)
        t0 = float(t_s)
        t_limit = t0 + self.horizon_s
        timed = []                      # (time, source, late)
        surfaces = {}                   # source -> S(r)
        for source in ("primary", "alternative"):
            ev = row.event if source == "primary" else row.alternative
            if ev is None:
                continue
            if isinstance(ev, TimeEvent):
                tau = self._time_event_epoch(ev)     # known in advance: never "missed",
                timed.append((max(tau, t0), source, tau < t0))    # even beyond the horizon
            else:
                surfaces[source] = self.surface_function(ev, t0)
        backup = self.surface_function(row.backup, t0) if row.backup is not None else None
        if timed:
            t_limit = min(t_limit, min(t for t, _, _ in timed))

        found, backup_hit = None, None
        if surfaces or backup is not None:
            t_a, x_a = t0, x0
            s_a = {k: f(x_a[:3]) for k, f in surfaces.items()}
            b_a = backup(x_a[:3]) if backup is not None else None
            while t_a < t_limit and found is None:
                t_b = min(t_a + self.sample_step_s, t_limit)
                x_b = self.predictor(x_a, t_a, t_b)
                for source, f in surfaces.items():
                    s_b = f(x_b[:3])
                    if s_a[source] < 0.0 <= s_b:                    # − → + only
                        tau, x_tau = self._refine(f, x_a, t_a, t_b)
                        if found is None or tau < found[0]:
                            found = (tau, x_tau, source)
                    s_a[source] = s_b
                if backup is not None:
                    bb = backup(x_b[:3])
                    if backup_hit is None and b_a < 0.0 <= bb:
                        backup_hit = self._refine(backup, x_a, t_a, t_b)
                    b_a = bb
                t_a, x_a = t_b, x_b
        if timed:
            tau, source, late = min(timed)
            if found is None or tau <= found[0]:
                x_tau = self.predictor(x0, t0, tau) if tau > t0 else x0.copy()
                return EventPrediction(tau, x_tau, source, self.row_index, self.repetition, late)
        if found is not None:
            return EventPrediction(found[0], found[1], found[2], self.row_index, self.repetition)
        if backup_hit is not None:
            return EventPrediction(backup_hit[0], backup_hit[1], "backup", self.row_index,
                                   self.repetition)
        tc = t0 + self.contingency_delay_s
        return EventPrediction(tc, self.predictor(x0, t0, tc), "contingency", self.row_index,
                               self.repetition)

    def _refine(self, f, x_a, t_a, t_b):
        """Root of S on [t_a, t_b] by Brent's method on the predictor from (t_a, x_a)."""
        def g(tau):
            return f(self.predictor(x_a, t_a, tau)[:3]) if tau > t_a else f(x_a[:3])
        ga = g(t_a)
        if ga == 0.0:
            return t_a, x_a.copy()
        tau = brentq(g, t_a, t_b, xtol=self.time_tol_s)
        # Land on the + side (S ≥ 0) so the post-burn state cannot re-trigger the same − → +.
        tau = min(t_b, tau + self.time_tol_s) if g(tau) < 0.0 else tau
        return tau, self.predictor(x_a, t_a, tau)

    # ------------------------------------------------------------------ burn design
    def execute(self, prediction):
        """Design the burn of ``prediction`` (from :meth:`predict`) and advance the table."""
        if self.done:
            raise RuntimeError("command table already completed")
        if (prediction.row_index, prediction.repetition) != (self.row_index, self.repetition):
            raise ValueError(f"stale prediction for row {prediction.row_index} repetition "
                             f"{prediction.repetition}; the table is at row {self.row_index} "
                             f"repetition {self.repetition}")
        row = self.current_row
        man = row.maneuver
        t_b = float(prediction.time_s)
        x_m = np.asarray(prediction.state, float).reshape(6)
        finished = False                  # a policy row's terminal step ends the row early
        if isinstance(man, TerminatorOrbitInsertion):
            _, v_to = self.toi_designer(t_b, x_m)
            burn = BurnCommand(t_b, np.asarray(v_to, float) - x_m[3:], None, None, self.row_index,
                               self.repetition, prediction.source, man.type, None)
            duration = None
        else:
            if isinstance(man, HoverManeuver):
                target = np.asarray(man.point_m, float)
            elif isinstance(man, PolicyManeuver):
                target, policy_duration, finished = self.policies[man.policy](t_b, x_m.copy())
                target = np.asarray(target, float).reshape(3)
                if not policy_duration > 0:
                    raise ValueError(f"policy {man.policy!r} returned a transfer time "
                                     f"{policy_duration} s (must be > 0)")
            elif isinstance(man, ApproachManeuver):
                target = np.array([approach_target_x(x_m[0], man.goal_x_m, row.repetitions,
                                                     self.repetition), 0.0, 0.0])
            elif man.target_m == "terminator_orbit":
                target = np.asarray(self.toi_designer(t_b, x_m)[0], float)
            else:
                target = np.asarray(man.target_m, float)
            duration = policy_duration if isinstance(man, PolicyManeuver) else man.duration_s
            sol = solve_tpbvp(self.dynamics, x_m[:3], t_b, target, t_b + duration,
                              v_before_m_s=x_m[3:], **self.tpbvp_options)
            burn = BurnCommand(t_b, sol.delta_v_m_s, target, t_b + duration, self.row_index,
                               self.repetition, prediction.source, man.type, sol)
        self.history.append(burn)
        self.last_burn_time_s = t_b
        self.last_transfer_duration_s = duration
        self.repetitions_done += 1
        if finished or self.repetitions_done >= row.repetitions:
            self.row_index += 1
            self.repetitions_done = 0
        return burn

    def step(self, t_s, state):
        """predict + execute in one call: (prediction, burn), or (None, None) when done."""
        pred = self.predict(t_s, state)
        return (None, None) if pred is None else (pred, self.execute(pred))


# ----------------------------------------------------------------------------- frame planner
@dataclass
class TableFrameStatus:
    """Command-table state after planning one frame (GuidanceStatus fields).

    row_index: 0-based row of the next or locked event (−1 once completed); repetition
    (1-based); source of the predicted event ("" if none); predicted_event_s τ [s] (NaN if
    none); surface_value: :meth:`CommandTableExecutor.event_value` at the estimate; locked,
    designed: τ fixed / its burn designed; completed; burns: burns designed so far.
    """

    row_index: int
    repetition: int
    source: str
    predicted_event_s: float
    surface_value: float
    locked: bool
    designed: bool
    completed: bool
    burns: int


class CommandTableGuidance:
    """Flies a command table frame by frame with the thesis's timing (Takahashi 2022 §6.1.2).

    Per frame, from the estimate x (6,) [m, m/s] at the frame start t (Hill frame):

    1. while no burn is locked or pending, predict the next event with ``executor``
       (:meth:`CommandTableExecutor.predict`) after every navigation update (the thesis's EKF
       prediction per image; between updates the cached prediction stands);
    2. lock rule (:func:`lock_due`): once τ − t ≤ ``lock_window_s`` (Δt_image + 2δt) τ is
       fixed for good and images are requested at τ − 2δt, τ − δt and τ + δt
       (:func:`burn_image_schedule`; those later than t);
    3. at the first frame start t ≥ τ − 2δt the burn is designed from that estimate
       (propagated to τ by the executor's predictor; :meth:`CommandTableExecutor.execute`,
       which advances the table) and flown as a finite burn of ``burn_duration_s`` from τ
       (:func:`gnc_nodes.flight.tpbvp_hover.finite_burn`); with ``frame_length_s`` a burn
       that would cross a frame boundary starts earlier, at that boundary minus its duration
       and a 1-s margin, and is designed from that epoch (at most 61 s before τ), so that every
       burn lies in one frame (the ΔV meter's reading is inserted per frame); without it a
       crossing burn is split into contiguous pieces;
    4. the next event is predicted only from an estimate after the burn's end (the ΔV
       meter's reading inserted). A missed surface gives the executor's contingency event
       (2.5 δt after the update), locked and flown the same way.

    δt = ``delta_t_s`` [s]; frame_length_s [s]: the lockstep frames t_start + k L of the
    calls (None: no fitting). ``designed`` keeps every (BurnCommand, Burn).
    """

    def __init__(self, executor: CommandTableExecutor, burn_duration_s=60.0,
                 delta_t_s=DEFAULT_DELTA_T_S, lock_window_s=7200.0 + 2 * DEFAULT_DELTA_T_S,
                 frame_length_s=None):
        if not burn_duration_s > 0 or not delta_t_s > 0 or not lock_window_s > 2 * delta_t_s:
            raise ValueError("need burn_duration_s > 0, delta_t_s > 0 and "
                             "lock_window_s > 2 delta_t_s")
        if frame_length_s is not None and not frame_length_s >= burn_duration_s:
            raise ValueError(f"a {burn_duration_s} s burn does not fit a {frame_length_s} s frame")
        self.frame_length_s = None if frame_length_s is None else float(frame_length_s)
        self.executor = executor
        self.burn_duration_s = float(burn_duration_s)
        self.delta_t_s = float(delta_t_s)
        self.lock_window_s = float(lock_window_s)
        self.prediction: Optional[EventPrediction] = None   # cached, not locked
        self.locked: Optional[EventPrediction] = None
        self.pending = None                                  # designed Burn not yet flown
        self.designed: list = []                             # (BurnCommand, Burn) pairs

    @property
    def done(self):
        """Table completed and its last burn flown (or under way)."""
        return self.executor.done and self.locked is None

    def _burn_epoch(self, tau, t_start):
        """τ, or the latest start ≤ τ at which the burn ends ``BURN_FRAME_MARGIN_S`` before the
        end of τ's frame (so an execution timing error cannot push it into the next)."""
        if self.frame_length_s is None:
            return tau
        L = self.frame_length_s
        frame_end = t_start + (math.floor((tau - t_start) / L + 1e-9) + 1) * L
        return min(tau, frame_end - self.burn_duration_s - BURN_FRAME_MARGIN_S)

    def plan_frame(self, t_start, t_end, x_estimate, updated=True):
        """Burns of [t_start, t_end) [s], image requests [(time_s, label)] and the status.

        updated: the estimate took a measurement this frame (re-predict); a frame without
        one reuses the cached prediction. Raises RuntimeError naming the row if the burn
        design fails (e.g. a TPBVP that does not converge).
        """
        ex = self.executor
        x = np.asarray(x_estimate, float).reshape(6)
        requests = []
        if self.pending is not None and self.pending.end_s <= t_start:
            self.pending = None
        if self.locked is None and self.pending is None and not ex.done:
            if self.prediction is None or updated:
                self.prediction = ex.predict(t_start, x)
            pred = self.prediction
            if lock_due(pred.time_s, t_start, self.lock_window_s):
                self.locked, self.prediction = pred, None
                requests = [(t, label) for t, label in
                            burn_image_schedule(pred.time_s, self.delta_t_s) if t > t_start]
        just_designed = False
        if self.locked is not None and t_start >= self.locked.time_s - 2 * self.delta_t_s - 1e-6:
            lock = self.locked
            tau = self._burn_epoch(max(lock.time_s, t_start), t_start)
            x_tau = ex.predictor(x, t_start, tau) if tau > t_start else x.copy()
            try:
                cmd = ex.execute(replace(lock, time_s=tau, state=x_tau))
            except Exception as exc:
                raise RuntimeError(f"command table row {lock.row_index + 1} repetition "
                                   f"{lock.repetition} ({lock.source} event at t = {tau:.0f} s): "
                                   f"burn design failed: {exc}") from exc
            self.pending = finite_burn(tau, cmd.delta_v_m_s, self.burn_duration_s)
            self.designed.append((cmd, self.pending))
            self.locked, just_designed = None, True
        burns = []
        if self.pending is not None:
            piece = burn_in_frame(self.pending, t_start, t_end)
            if piece is not None:
                burns.append(piece)
        shown = self.locked or self.prediction
        if just_designed:                       # the event's τ (the burn may start earlier)
            row, rep, source, tau = lock.row_index, lock.repetition, lock.source, lock.time_s
        elif shown is not None:
            row, rep, source, tau = shown.row_index, shown.repetition, shown.source, shown.time_s
        else:
            row, rep, source, tau = (-1 if ex.done else ex.row_index), ex.repetition, "", float("nan")
        status = TableFrameStatus(
            row_index=int(row), repetition=int(rep), source=source,
            predicted_event_s=float(tau), surface_value=float(ex.event_value(t_start, x)),
            locked=self.locked is not None or just_designed, designed=just_designed,
            completed=ex.done, burns=len(self.designed))
        return burns, requests, status
