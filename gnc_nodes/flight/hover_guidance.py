"""Body-fixed hovering guidance: GDTS with open loop and an altitude dead-band.

Broschart (2006) §3.3 / §4.3 (GDTS w/OL, after Sawai et al.), §4.2 (ZVS design
rule), §5.4.2 (fixed-duration burns, Eq. 5.45). All vectors are in the
small-body-fixed rotating frame; m, s, m/s^2 (thrust is acceleration).

* Open loop T_OL = -dU/dr|r0 + w x w x r0 (Eq. 3.1) cancels the full nominal
  acceleration a0 = dV/dr|r0 (Eq. 5.2), making r0 an equilibrium.
* v1..v3: eigenvectors of d2U/dr2 at r0; v3 is the one most nearly along
  gravity, oriented away from the body; v1 has the larger of the other two
  eigenvalues. Altitude sensed along s_hat = -v3, dead-band thrust
  T_DB = -T_m sgn(h - h0) v3 (Eq. 3.5-3.6 with c_hat = sgn(h - h0) v3).
* A 1-D dead-band only bounds a "+,+,-" zero-velocity surface (Table 4.1); the
  ZVS type comes from :mod:`gnc_nodes.models.rotating_frame`.
* :class:`HoverGuidance` predicts the estimated trajectory over a frame with the
  same linear model as the filter and schedules fixed-duration burns
  t_dV = 2 |v- . v3| / T_m (Eq. 5.45) at the predicted outward crossings
  (the §5.4.2 recommendation). The same planner flies the IATNS sliding dead-band
  descent (§6.6, :func:`iatns_descent_setup`): no open loop, burn axis −â₀, altitude along
  the surface normal, target altitude sliding down at a constant rate, burns that reverse
  the margin rate at the moving boundary (:func:`~gnc_nodes.flight.deadbands.moving_band_burn`).
  :class:`SampledDeadbandLaw` is the naive
  sampled law of Eq. 3.5 whose late on/off timing pumps up the Jacobi
  constant (§5.4.2 (b)).
"""
import warnings
from typing import List, NamedTuple, Optional

import numpy as np

from gnc_nodes.flight.deadbands import moving_band_burn, reflection_burn
from gnc_nodes.flight.linear_propagation import LinearPropagator
from gnc_nodes.models import measurements as meas
from gnc_nodes.models.thrust import Burn, ThrustSchedule

BOUNDED_1D_ZVS = "+,+,-"


class HoverSetup(NamedTuple):
    """Quantities fixed at set-up for hover point r0 (body-fixed)."""
    r0: np.ndarray               # hover point [m]
    open_loop_acc: np.ndarray    # T_OL [m/s^2] (Eq. 3.1)
    a0: np.ndarray               # nominal acceleration without thrust dV/dr|r0 [m/s^2] (Eq. 5.2)
    a0_norm: float               # ||a0|| [m/s^2]
    alphas: np.ndarray           # eigenvalues (alpha1, alpha2, alpha3) of d2U/dr2|r0 [1/s^2]
    v1: np.ndarray
    v2: np.ndarray
    v3: np.ndarray               # ~ along gravity, pointing away from the body
    zvs_eigenvalues: np.ndarray  # eigenvalues of d2J/dr2|r0, descending [1/s^2] (Eq. 4.33)
    zvs_type: str                # e.g. "+,+,-"
    s_hat: np.ndarray            # altimeter boresight -v3
    h0: float                    # nominal altitude along s_hat [m]
    gamma: float                 # dead-band half width [m]
    k_thrust: float              # T_m / ||a0||
    thrust_max: float            # T_m [m/s^2]
    law: str = "gdts"            # "gdts" (GDTS w/OL, v3 axis) or "iatns" (no open loop, -a0_hat axis)
    deadband_sides: str = "both"  # "both", or "lower": only h < h0 - gamma fires (one-sided)


def _gradient_frame(gravity, r0):
    """Eigenvalues (alpha1, alpha2, alpha3) and vectors v1, v2, v3 of d2U/dr2 at r0 (§4.3)."""
    alphas, vecs = np.linalg.eigh(np.asarray(gravity.gradient_matrix(r0), float))
    g_hat = np.asarray(gravity.acceleration(r0), float)
    g_hat = g_hat / np.linalg.norm(g_hat)
    i3 = int(np.argmax(np.abs(vecs.T @ g_hat)))
    v3 = vecs[:, i3] * (-1.0 if vecs[:, i3] @ g_hat > 0.0 else 1.0)    # away from the body
    rest = [i for i in range(3) if i != i3]
    i1, i2 = sorted(rest, key=lambda i: -alphas[i])
    return alphas[[i1, i2, i3]], vecs[:, i1], vecs[:, i2], v3


def iatns_descent_setup(gravity, spin_rate, shape, r0, gamma_m=2.0, k_thrust=60.0,
                          dynamics=None, deadband_sides="lower"):
    """IATNS set-up at the descent start r0 [m] (Broschart §3.4.1, §6.6): no open loop,
    altitude along ŝ = −n̂ (normal through r0), dead-band axis v3 := −â₀ (â₀ the nominal
    acceleration direction), T_m = k ||a0||, as a :class:`HoverSetup` for :class:`HoverGuidance`;
    the geometry comes from :func:`gnc_nodes.flight.descent.sliding_descent_setup`. Defaults
    are the §6.6.3 values, with the one-sided band of §6.6.1 (deadband_sides="lower"). Raises
    ValueError where IATNS is unusable (â₀ pointing away from the body)."""
    from gnc_nodes.flight.descent import sliding_descent_setup as descent_geometry
    if dynamics is None:
        from gnc_nodes.models.rotating_frame import RotatingBodyDynamics
        dynamics = RotatingBodyDynamics(gravity, spin_rate)
    d = descent_geometry(dynamics, shape, r0, gamma_m=gamma_m, k_thrust=k_thrust,
                         deadband_sides=deadband_sides)
    alphas, v1, v2, _ = _gradient_frame(gravity, d.r0)
    zvs_eig, _, zvs_type = dynamics.zvs_signature(d.r0)
    return HoverSetup(d.r0, np.zeros(3), d.a0, float(np.linalg.norm(d.a0)), alphas, v1, v2,
                      -d.a0_hat, np.asarray(zvs_eig, float), zvs_type, d.s_hat, d.h_start,
                      d.gamma, float(k_thrust), d.thrust_max, "iatns", d.deadband_sides)


def hover_setup(gravity, spin_rate, shape, r0, gamma_m=10.0, k_thrust=80.0, dynamics=None):
    """GDTS w/OL set-up at r0 [m] (Eqs. 3.1, 4.33, 5.2; §4.3, §4.11); warns unless ZVS is "+,+,-"."""
    if dynamics is None:
        from gnc_nodes.models.rotating_frame import RotatingBodyDynamics
        dynamics = RotatingBodyDynamics(gravity, spin_rate)
    if not k_thrust > 1.0:
        raise ValueError("k_thrust must exceed 1 (T_m > ||a0||)")
    if not 50.0 <= k_thrust <= 100.0:
        warnings.warn(f"k_thrust={k_thrust} outside the thesis range 50-100 (§6.6.1)", stacklevel=2)
    r0 = np.array(r0, float)
    zero = np.zeros(3)
    a0 = np.asarray(dynamics.acceleration(r0, zero, zero), float)      # dU/dr - w x w x r0
    t_ol = -a0                                                         # Eq. 3.1
    alphas, v1, v2, v3 = _gradient_frame(gravity, r0)
    zvs_eig, _, zvs_type = dynamics.zvs_signature(r0)
    if zvs_type != BOUNDED_1D_ZVS:
        warnings.warn(f"ZVS at r0 is {zvs_type!r}: a 1-D altitude dead-band only bounds "
                      f"'{BOUNDED_1D_ZVS}' (Broschart Table 4.1)", stacklevel=2)
    s_hat = -v3
    h0 = meas.altimeter_range(shape, r0, s_hat)
    if not np.isfinite(h0):
        raise ValueError("altimeter boresight -v3 from r0 misses the onboard shape")
    a0_norm = float(np.linalg.norm(a0))
    return HoverSetup(r0, t_ol, a0, a0_norm, alphas, v1, v2, v3,
                      np.asarray(zvs_eig, float), zvs_type, s_hat, float(h0), float(gamma_m),
                      float(k_thrust), float(k_thrust) * a0_norm)


class GuidanceStatus(NamedTuple):
    """Per-frame guidance report."""
    zvs_type: str
    altitude_est_m: float          # estimated altitude along s_hat at the plan start
    altitude_sigma_m: float        # 1-sigma of that estimate from P (NaN if no P)
    altitude_error_m: float        # altitude_est - h0
    crossing_time_s: float         # first predicted outward crossing in the frame (NaN if none)
    n_burns: int
    delta_v_mps: float             # commanded integral of |T| dt over the frame, open loop included
    carried_burn_s: float          # burn time clipped at the frame end, executed next frame
    altitude_target_m: float = np.nan   # target altitude h0 at the plan start [m]


class FramePlan(NamedTuple):
    """Commands for one frame: thrust = open_loop_acc + burns (start_s, duration_s, acc)."""
    t_start: float
    t_end: float
    open_loop_acc: np.ndarray
    burns: List[Burn]
    status: GuidanceStatus


class HoverGuidance:
    """GDTS w/OL altitude dead-band with fixed-duration burns at predicted crossings (Eq. 5.45).

    gravity, spin_rate [rad/s], shape: onboard models; r0: hover point [m];
    gamma_m: dead-band half width [m]; k_thrust: T_m / ||a0|| (thesis 50-100);
    sample_dt: altitude sampling step of the frame prediction [s];
    min_burn_s: floor on a burn's duration [s] (0 = pure Eq. 5.45);
    prefilter_pad_m: safety pad [m] of the linear altitude prefilter that skips exact ray
    casts for samples certainly inside the band (None: ray-cast every sample);
    dynamics: RotatingBodyDynamics (built if None);
    setup: a prepared :class:`HoverSetup` (e.g. :func:`iatns_descent_setup`) instead of the
    GDTS set-up at r0; descent_rate_m_s: the target altitude slides down as
    h0(t) = setup.h0 − rate (t − t_ref_s) (0: hovering).

    Burns clipped at a frame end are carried over: the remainder is commanded
    from the start of the next planned frame, and no new crossing is searched
    for until it ends.
    """

    def __init__(self, gravity, spin_rate, shape, r0, gamma_m=10.0, k_thrust=80.0,
                 sample_dt=0.5, min_burn_s=0.0, max_burns_per_frame=20, prefilter_pad_m=0.5,
                 dynamics=None, setup: Optional[HoverSetup] = None, descent_rate_m_s=0.0,
                 t_ref_s=0.0):
        if dynamics is None:
            from gnc_nodes.models.rotating_frame import RotatingBodyDynamics
            dynamics = RotatingBodyDynamics(gravity, spin_rate)
        self.setup = setup if setup is not None else hover_setup(
            gravity, spin_rate, shape, r0, gamma_m, k_thrust, dynamics)
        self.dynamics = dynamics
        self.descent_rate = float(descent_rate_m_s)
        self.t_ref = float(t_ref_s)
        self.shape = shape
        self.sample_dt = float(sample_dt)
        self.min_burn_s = float(min_burn_s)
        self.max_burns = int(max_burns_per_frame)
        self.prefilter_pad_m = None if prefilter_pad_m is None else float(prefilter_pad_m)
        self.prop = LinearPropagator(dynamics)
        self._carry: Optional[Burn] = None
        self._committed = ThrustSchedule(self.setup.open_loop_acc)

    @property
    def zvs_type(self):
        return self.setup.zvs_type

    def target_altitude(self, t):
        """h0(t) [m]: setup.h0 while hovering, sliding down at descent_rate during a descent."""
        return self.setup.h0 - self.descent_rate * (np.asarray(t, float) - self.t_ref)

    def altitude(self, r):
        """Altitude along s_hat on the onboard shape [m], (3,) or (N, 3) positions."""
        return meas.altimeter_range(self.shape, r, self.setup.s_hat)

    # ------------------------------------------------------------------ planning
    def _sampled_altitudes(self, states, h0):
        """Altitude h (N,) and surface normal (N, 3) along s_hat for sampled states (N, 6).

        With ``prefilter_pad_m`` set, exact (vectorised) ray casts are made only where the
        facet-plane prediction h(r_0) + dh/dr (r - r_0) from the first sample comes within
        pad + |r - r_0| of a band edge (the |r - r_0| term bounds the error of a surface slope
        change of up to 45 deg under the beam), plus the sample before each such one; elsewhere
        the sample is certainly inside the band and the linear value is kept.
        """
        su = self.setup
        r = states[:, :3]
        if self.prefilter_pad_m is None:
            return meas.altimeter_range_normal(self.shape, r, su.s_hat)
        h_start, n_start = meas.altimeter_range_normal(self.shape, r[0], su.s_hat)
        if not np.isfinite(h_start):
            return meas.altimeter_range_normal(self.shape, r, su.s_hat)
        dr = r - r[0]
        h = h_start + dr @ meas.altimeter_jacobian(h_start, n_start, su.s_hat)
        n = np.tile(n_start, (len(r), 1))
        pad = self.prefilter_pad_m + np.sqrt(np.einsum("ij,ij->i", dr, dr))
        need = np.abs(h - h0) >= su.gamma - pad
        need[:-1] |= need[1:]
        need[0] = False
        h[0] = h_start
        idx = np.flatnonzero(need)
        if len(idx):
            h[idx], n[idx] = meas.altimeter_range_normal(self.shape, r[idx], su.s_hat)
        return h, n

    def _first_crossing(self, times, states):
        """Index and refined time of the first outward dead-band crossing among sampled states."""
        su = self.setup
        h0 = self.target_altitude(times)
        h, n = self._sampled_altitudes(states, h0)
        dh = h - h0
        hdot = meas.altitude_rate(states[:, 3:], n, su.s_hat) + self.descent_rate  # d(h - h0)/dt
        outside = np.abs(dh) >= su.gamma
        if su.deadband_sides == "lower":
            outside &= dh < 0.0
        outward = dh * hdot > 0.0
        hits = np.flatnonzero(outside & outward)
        if len(hits) == 0:
            if np.any(np.isnan(h)):
                warnings.warn("predicted altimeter beam misses the onboard shape", stacklevel=3)
            return None, None
        i = int(hits[0])
        if i == 0:
            return i, times[0]
        if not outside[i - 1]:
            f0, f1 = abs(dh[i - 1]) - su.gamma, abs(dh[i]) - su.gamma
        else:                      # already outside, turned outward between samples
            f0, f1 = np.sign(dh[i]) * hdot[i - 1], np.sign(dh[i]) * hdot[i]
        frac = f0 / (f0 - f1) if f1 != f0 else 1.0
        return i, times[i - 1] + np.clip(frac, 0.0, 1.0) * (times[i] - times[i - 1])

    def _grid(self, t_from, t_end):
        n = int(np.floor((t_end - t_from) / self.sample_dt + 1e-9))
        times = t_from + self.sample_dt * np.arange(n + 1)
        if t_end - times[-1] > 1e-9:
            times = np.append(times, t_end)
        return times

    def plan_frame(self, t_start, t_end, x_est, P_est=None, t_est=None) -> FramePlan:
        """Open loop + burns for the frame [t_start, t_end] [s] from the estimate x_est (6,) at t_est.

        t_est defaults to t_start; an earlier estimate is first predicted to
        t_start with the commands already issued. Gravity is linearised about
        the estimated position (same model as the filter).
        """
        su = self.setup
        x = np.array(x_est, float)
        t_est = t_start if t_est is None else float(t_est)
        self.prop.linearize(x[:3])
        if t_est < t_start:
            x = self.prop.propagate(x, t_est, t_start, self._committed, cache=False)

        alt_est = float(self.altitude(x[:3]))
        alt_sigma = np.nan
        if P_est is not None and np.isfinite(alt_est):
            _, n = meas.altimeter_range_normal(self.shape, x[:3], su.s_hat)
            jac = meas.altimeter_jacobian(alt_est, n, su.s_hat)
            alt_sigma = float(np.sqrt(jac @ np.asarray(P_est)[:3, :3] @ jac))

        burns: List[Burn] = []
        t_from, x_from = float(t_start), x
        carried = 0.0
        if self._carry is not None and self._carry.end_s > t_start:
            c = self._carry
            start = max(c.start_s, t_start)
            dur = min(c.end_s, t_end) - start
            burns.append(Burn(start, dur, c.acc))
            sched = ThrustSchedule(su.open_loop_acc, burns)
            x_from = self.prop.propagate(x_from, t_from, start + dur, sched, cache=False)
            t_from = start + dur
            if c.end_s > t_end:
                carried = c.end_s - t_end
        self._carry = Burn(t_end, carried, burns[0].acc) if carried > 0.0 else None

        crossing_time = np.nan
        while self._carry is None and len(burns) < self.max_burns and t_end - t_from > 1e-9:
            times = self._grid(t_from, t_end)
            sched = ThrustSchedule(su.open_loop_acc, burns)
            states = self.prop.sample(x_from, t_from, times, sched)
            i, t_c = self._first_crossing(times, states)
            if i is None:
                break
            x_c = states[0] if i == 0 else self.prop.step(states[i - 1], t_c - times[i - 1],
                                                          sched.acc_at(times[i - 1]), cache=False)
            h_c, n_c = meas.altimeter_range_normal(self.shape, x_c[:3], su.s_hat)
            h_c = float(h_c)
            if not np.isfinite(h_c):
                break
            side = np.sign(h_c - float(self.target_altitude(t_c)))
            if su.law == "iatns":        # margin m = side (h - h0) - gamma and its rate
                grad_m = side * meas.altimeter_jacobian(h_c, n_c, su.s_hat)
                outward_rate = float(grad_m @ x_c[3:]) + side * self.descent_rate
            else:
                outward_rate = side * float(x_c[3:] @ su.v3)
            if outward_rate <= 0.0:
                # Altitude rises only through topography while the v3 component already points
                # back toward the band: a reflecting burn would push the wrong way. Skip ahead.
                j = max(i, 1)
                if j >= len(times):
                    break
                t_from, x_from = float(times[j]), states[j]
                continue
            if np.isnan(crossing_time):
                crossing_time = float(t_c)
            if su.law == "iatns":
                a_nat = self.dynamics.acceleration(x_c[:3], x_c[3:], None)
                burn = moving_band_burn(t_c, outward_rate, grad_m, side * su.v3, su.thrust_max,
                                        a_nat, self.min_burn_s)
            else:
                burn = reflection_burn(t_c, x_c[3:], side * su.v3, su.thrust_max,
                                       self.min_burn_s)                        # Eq. 5.45
            dur, acc = burn.duration_s, burn.acc
            if t_c + dur > t_end:
                self._carry = Burn(t_end, t_c + dur - t_end, acc)
                carried = self._carry.duration_s
                dur = t_end - t_c
            burns.append(Burn(float(t_c), float(dur), acc))
            if self._carry is not None:
                break
            sched = ThrustSchedule(su.open_loop_acc, burns)
            x_from = self.prop.propagate(x_c, t_c, t_c + dur, sched, cache=False)
            t_from = t_c + dur

        self._committed = ThrustSchedule(su.open_loop_acc, burns)
        h0_start = float(self.target_altitude(t_start))
        status = GuidanceStatus(su.zvs_type, alt_est, alt_sigma, alt_est - h0_start, crossing_time,
                                len(burns), self._committed.delta_v(t_start, t_end), carried,
                                h0_start)
        return FramePlan(float(t_start), float(t_end), su.open_loop_acc.copy(), burns, status)


class SampledDeadbandLaw:
    """Naive sampled altitude dead-band (Eqs. 3.5-3.7, GDTS c_hat = sgn(h - h0) v3).

    At each altimeter sample fire T_m toward the band while |h - h0| >= gamma,
    hold the command until the next sample (zero-order hold). Reproduces the
    late-on/late-off Jacobi growth of §5.4.2 (b); not for flight use.
    """

    def __init__(self, setup: HoverSetup):
        self.setup = setup

    def deadband_acc(self, h_measured):
        """T_DB [m/s^2] for one measured altitude [m] (zero inside the band or for NaN)."""
        su = self.setup
        dh = h_measured - su.h0
        if not np.isfinite(dh) or abs(dh) < su.gamma:
            return np.zeros(3)
        return -np.sign(dh) * su.thrust_max * su.v3

    def command(self, h_measured):
        """Total thrust T_OL + T_DB [m/s^2] (Eq. 3.7)."""
        return self.setup.open_loop_acc + self.deadband_acc(h_measured)

    def plan_from_samples(self, times, ranges, t_end) -> FramePlan:
        """Burns for a frame from altimeter samples (times [s], ranges [m]) held to the next sample.

        Consecutive firing samples with the same direction merge into one burn;
        the last sample's command is held to t_end.
        """
        times = np.asarray(times, float)
        edges = np.append(times[1:], t_end)
        burns: List[Burn] = []
        for t0, t1, h in zip(times, edges, np.asarray(ranges, float)):
            acc = self.deadband_acc(h)
            if not acc.any():
                continue
            if burns and abs(burns[-1].end_s - t0) < 1e-12 and np.array_equal(burns[-1].acc, acc):
                b = burns[-1]
                burns[-1] = Burn(b.start_s, t1 - b.start_s, acc)
            else:
                burns.append(Burn(float(t0), float(t1 - t0), acc))
        t_start = float(times[0]) if len(times) else float(t_end)
        su = self.setup
        status = GuidanceStatus(su.zvs_type, np.nan, np.nan, np.nan, np.nan, len(burns),
                                ThrustSchedule(su.open_loop_acc, burns).delta_v(t_start, t_end), 0.0)
        return FramePlan(t_start, float(t_end), su.open_loop_acc.copy(), burns, status)
