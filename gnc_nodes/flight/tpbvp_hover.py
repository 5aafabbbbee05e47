"""Fixed-point hovering in the Hill frame by periodic TPBVP transfers (Takahashi 2022 §2.4.3).

Notes ``takahashi_2022_autonomous_exploration.md`` §4.1, §5.2: every ``interval_s`` the
spacecraft targets the hover point r_h one interval later with a two-point boundary-value
transfer (:func:`gnc_nodes.flight.tpbvp.solve_tpbvp`, CW seed + Newton / continuation) from
the current estimate, under the onboard dynamics model. The thesis's burns are impulses; the
emulation's thrusters fire finite burns, so the impulse ΔV is flown as a constant
acceleration ΔV / ``burn_duration_s`` starting at the burn epoch (the transfer is solved
from that epoch; the few metres the finite burn costs are corrected by the next transfer).
Frames: Hill frame of :mod:`gnc_nodes.models.hill`; SI units.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gnc_nodes.flight.tpbvp import TPBVPConvergenceError, solve_tpbvp
from gnc_nodes.models.thrust import Burn

__all__ = ["TransferHoverGuidance", "TransferPlan", "finite_burn", "burn_in_frame"]


def finite_burn(t_s, delta_v_m_s, burn_duration_s) -> Burn:
    """The impulse ΔV (3,) [m/s] at t_s [s] flown as a constant acceleration ΔV / duration
    from t_s for ``burn_duration_s`` [s] (the one home of this finite-burn rule)."""
    if not burn_duration_s > 0:
        raise ValueError(f"burn_duration_s must be > 0, got {burn_duration_s}")
    return Burn(float(t_s), float(burn_duration_s),
                np.asarray(delta_v_m_s, float).reshape(3) / float(burn_duration_s))


def burn_in_frame(burn: Burn, t_start, t_end):
    """The part of ``burn`` inside the frame [t_start, t_end) [s] (a Burn, or None): a burn
    that straddles a frame boundary is flown as contiguous pieces, one per frame."""
    a, b = max(burn.start_s, t_start), min(burn.end_s, t_end)
    return Burn(a, b - a, burn.acc) if b > a else None


@dataclass
class TransferPlan:
    """One planned transfer: epoch [s], ΔV (3,) [m/s], the finite burn, Newton iterations."""

    t_s: float
    delta_v_m_s: np.ndarray
    burn: Burn
    iterations: int
    method: str


class TransferHoverGuidance:
    """Per-frame planner of periodic TPBVP transfers back to a hover point.

    dynamics: :class:`gnc_nodes.models.hill.HillFrameDynamics` (the onboard model);
    hover_point_m (3,) [m]; interval_s: time between burns and transfer time [s];
    burn_duration_s: finite-burn length [s] (≤ the frame, so a burn never straddles frames);
    t_ref_s: epoch of the first burn [s]. ``plans`` keeps every transfer planned.
    """

    def __init__(self, dynamics, hover_point_m, interval_s, burn_duration_s=60.0, t_ref_s=0.0):
        if not interval_s > 0 or not burn_duration_s > 0 or burn_duration_s >= interval_s:
            raise ValueError("need interval_s > burn_duration_s > 0")
        self.dynamics = dynamics
        self.hover_point = np.asarray(hover_point_m, float).reshape(3)
        self.interval = float(interval_s)
        self.burn_duration = float(burn_duration_s)
        self.t_ref = float(t_ref_s)
        self.plans: list[TransferPlan] = []

    def burn_epochs(self, t_start, t_end):
        """Burn epochs t_ref + k·interval (k ≥ 0) in [t_start, t_end) [s]."""
        k0 = max(0, int(np.ceil((t_start - self.t_ref) / self.interval - 1e-9)))
        k1 = int(np.ceil((t_end - self.t_ref) / self.interval - 1e-9))
        return [self.t_ref + k * self.interval for k in range(k0, k1)]

    def plan_frame(self, t_start, t_end, x_estimate) -> list[Burn]:
        """Burns of the frame [t_start, t_end) from the estimate x (6,) [m, m/s] at t_start.

        A burn epoch must coincide with the frame start (the estimate's time): the scenario
        makes the interval a multiple of the frame length. Raises ValueError otherwise, and
        RuntimeError naming the epoch if the transfer does not converge.
        """
        burns = []
        for t_burn in self.burn_epochs(t_start, t_end):
            if abs(t_burn - t_start) > 1e-6:
                raise ValueError(f"burn epoch {t_burn} s is not a frame start ({t_start} s): "
                                 "make the interval a multiple of the frame length")
            if t_burn + self.burn_duration > t_end + 1e-9:
                raise ValueError(f"a {self.burn_duration} s burn does not fit the frame "
                                 f"[{t_start}, {t_end}] s")
            x = np.asarray(x_estimate, float)
            try:
                sol = solve_tpbvp(self.dynamics, x[:3], t_burn, self.hover_point,
                                  t_burn + self.interval, v_before_m_s=x[3:])
            except TPBVPConvergenceError as exc:
                raise RuntimeError(f"hover transfer at t = {t_burn:.0f} s: {exc}") from None
            burn = finite_burn(t_burn, sol.delta_v_m_s, self.burn_duration)
            self.plans.append(TransferPlan(t_burn, sol.delta_v_m_s, burn, sol.iterations,
                                           sol.method))
            burns.append(burn)
        return burns
