"""Impulsive manoeuvre transition for a filter state that carries ΔV and burn time τ.

Takahashi (2022) App. D (notes ``takahashi_2022_autonomous_exploration.md`` §2.2 and §7
item 4): the measured ΔV_i is not a measurement but an a priori *state element*, and the
burn time τ_i is one too. At t = τ_i the position is continuous and the velocity jumps by
ΔV_i; the state transition across the burn is (Eq. D.1)::

    Φ(t_{k+1}, t_k) = Φ(t_{k+1}, τ⁺) · Φ(τ⁺, τ⁻) · Φ(τ⁻, t_k)

with the jump matrix Φ(τ⁺, τ⁻) = ∂X(τ⁺)/∂X(τ⁻) equal to the identity except (Eqs. D.11-D.14)::

    ∂v⁺/∂ΔV = I₃            (D.11)
    ∂r⁺/∂τ  = −ΔV           (D.14: a later burn leaves the spacecraft behind by ΔV dτ)
    ∂r⁺/∂ΔV = 0, ∂v⁺/∂τ = 0 (D.12, D.13)

Eq. D.13 keeps only the δ-function term of ∂v̇/∂τ. In a rotating frame the acceleration
depends on velocity (Coriolis, ∂a/∂v = −2Ḟ z̃ in the Hill frame), and the exact first-order
jump is ∂v⁺/∂τ = −(∂a/∂v) ΔV (= 2Ḟ ẑ × ΔV in the Hill frame, ~1e-7 of ΔV per second of
τ at Bennu). :func:`impulse_transition` returns the thesis form by default and the exact
form when given ``accel_velocity_partial``; :func:`propagate_with_impulse` uses the exact
form so its STM matches finite differences of the propagated state.

State layout: ``X = [r (3), v (3), …]`` with the ΔV_i (3, same frame and units as v) and
τ_i (s) somewhere in the tail, described by :class:`ManeuverSlots`; any further elements
(C_SRP, R, μ, …) are constants across the burn, as the thesis notes after Eq. D.3.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["ManeuverSlots", "impulse_state_jump", "impulse_transition",
           "propagate_with_impulse"]


@dataclass(frozen=True)
class ManeuverSlots:
    """Where the manoeuvre elements sit in the state vector.

    delta_v_index: index of ΔV_x (ΔV occupies 3 consecutive elements); burn_time_index:
    index of τ [s]. Position is X[0:3] and velocity X[3:6] (the filters' convention).
    """

    delta_v_index: int = 6
    burn_time_index: int = 9

    @property
    def delta_v(self):
        """Slice of ΔV in the state."""
        return slice(self.delta_v_index, self.delta_v_index + 3)


def impulse_state_jump(x, slots=ManeuverSlots()):
    """X(τ⁺) from X(τ⁻): v ← v + ΔV, everything else unchanged (App. D). Returns a copy."""
    x = np.array(x, dtype=float)
    x[3:6] += x[slots.delta_v]
    return x


def impulse_transition(x, slots=ManeuverSlots(), accel_velocity_partial=None):
    """Φ(τ⁺, τ⁻) (n, n) of the impulsive burn for the state x (n,) at τ⁻.

    Thesis form (Eqs. D.11-D.14): identity plus ∂v/∂ΔV = I₃ and ∂r/∂τ = −ΔV.
    accel_velocity_partial: ∂a/∂v (3, 3) [1/s] at the burn (e.g. ``jacobian(t, x)[3:6, 3:6]``
    of :class:`gnc_nodes.models.hill.HillFrameDynamics`); when given, adds the exact
    ∂v/∂τ = −(∂a/∂v) ΔV that Eq. D.13 drops (zero in a non-rotating frame).
    """
    x = np.asarray(x, dtype=float)
    n = len(x)
    dv = x[slots.delta_v]
    tau = slots.burn_time_index
    phi = np.eye(n)
    phi[3:6, slots.delta_v] = np.eye(3)                                 # D.11
    phi[0:3, tau] = -dv                                                 # D.14
    if accel_velocity_partial is not None:
        phi[3:6, tau] = -np.asarray(accel_velocity_partial, float) @ dv  # exact D.13
    return phi


def _embed(phi6, n):
    out = np.eye(n)
    out[:6, :6] = phi6
    return out


def propagate_with_impulse(dynamics, x, t0, t1, slots=ManeuverSlots()):
    """(X(t1), Φ(t1, t0)) across one impulsive burn at τ = X[burn_time_index] (Eq. D.1).

    dynamics: any object with ``propagate_stm(x6, t0, t1) -> (x6, Φ6)`` and
    ``jacobian(t, x6) -> A (6, 6)`` (:class:`gnc_nodes.models.hill.HillFrameDynamics`).
    The tail elements are constants. The burn is applied when t0 ≤ τ < t1; otherwise the
    result is a plain coast. Φ's τ column includes the drift through the burn, so it is the
    exact derivative ∂X(t1)/∂τ to first order, and its ΔV column is Φ(t1, τ)[0; I].
    """
    x = np.asarray(x, dtype=float)
    n = len(x)
    tau = float(x[slots.burn_time_index])
    if not t0 <= tau < t1:
        x6, phi6 = dynamics.propagate_stm(x[:6], t0, t1)
        out = x.copy()
        out[:6] = x6
        return out, _embed(phi6, n)
    before6, phi_before = dynamics.propagate_stm(x[:6], t0, tau)
    x_minus = x.copy()
    x_minus[:6] = before6
    x_plus = impulse_state_jump(x_minus, slots)
    # Exact jump in τ: Φ(t1, τ)[f(x⁻) − f(x⁺)] = Φ(t1, τ)[−ΔV; a(v⁻) − a(v⁺)]; for forces
    # linear in v (Coriolis) a(v⁻) − a(v⁺) = −(∂a/∂v) ΔV, i.e. the accel_velocity_partial form.
    acc_v = dynamics.jacobian(tau, x_plus[:6])[3:6, 3:6]
    jump = impulse_transition(x_minus, slots, accel_velocity_partial=acc_v)
    after6, phi_after = dynamics.propagate_stm(x_plus[:6], tau, t1)
    out = x_plus.copy()
    out[:6] = after6
    return out, _embed(phi_after, n) @ jump @ _embed(phi_before, n)
