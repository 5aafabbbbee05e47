"""Model protocols the estimators are written against, plus linear reference models.

Every estimator in :mod:`gnc_nodes.estimation` sees the world only through two
protocols:

* :class:`DynamicsModel` — flow map x(t1) = phi(x(t0); t0, t1), its state
  transition matrix Phi = d x(t1) / d x(t0), and a vectorised flow for sigma
  points;
* :class:`MeasurementModel` — predicted measurement h(x), its Jacobian, a
  vectorised h for sigma points, and the measurement residual z - z_hat (which
  a model with angles overrides to wrap them).

Frames and units are the model's business: the filters never look inside a
state vector. :class:`DynamicsBase` and :class:`MeasurementBase` supply loop
fall-backs (``propagate_many``, ``h_many``), the plain residual ``z - z_hat``
and central-difference Jacobians (Moreno Villa 2018 §6.2.3, notes §4.5) for a
model that implements only the scalar functions.
"""
from __future__ import annotations

from typing import Callable, Protocol, Union, runtime_checkable

import numpy as np
from scipy.linalg import expm

__all__ = ["DynamicsModel", "MeasurementModel", "DynamicsBase", "MeasurementBase",
           "LinearDynamics", "LinearMeasurement", "numerical_jacobian"]


@runtime_checkable
class DynamicsModel(Protocol):
    """Flow of the state between two times (s); units and frame are the model's."""

    n: int  # state dimension

    def propagate(self, x, t0: float, t1: float) -> np.ndarray:
        """State at t1 from state x (n,) at t0; returns (n,)."""
        ...

    def propagate_stm(self, x, t0: float, t1: float) -> tuple[np.ndarray, np.ndarray]:
        """State at t1 (n,) and the state transition matrix Phi(t1, t0) (n, n)."""
        ...

    def propagate_many(self, X, t0: float, t1: float) -> np.ndarray:
        """Vectorised flow of k states X (k, n) -> (k, n) (sigma points)."""
        ...


@runtime_checkable
class MeasurementModel(Protocol):
    """Predicted measurement of a state; the residual knows about angle wrapping."""

    m: int  # measurement dimension

    def h(self, x) -> np.ndarray:
        """Predicted measurement (m,) of state x (n,)."""
        ...

    def jacobian(self, x) -> np.ndarray:
        """dh/dx at x, (m, n)."""
        ...

    def h_many(self, X) -> np.ndarray:
        """Vectorised h: (k, n) -> (k, m)."""
        ...

    def residual(self, z, z_hat) -> np.ndarray:
        """z - z_hat, (m,) or broadcast (k, m); angular components wrapped to (-pi, pi]."""
        ...


def numerical_jacobian(fun: Callable[[np.ndarray], np.ndarray], x, rel_step: float = 1e-5,
                       min_step: float = 1e-8, difference: Callable | None = None) -> np.ndarray:
    """Central-difference Jacobian d fun / d x, column by column.

    Step per component: max(rel_step * |x_i|, min_step) (Moreno Villa 2018 §6.2.3 uses a
    relative step of 1e-5, notes §4.5). ``difference(a, b)`` replaces a - b, so a
    measurement with angles passes its wrapping ``residual``.
    """
    x = np.asarray(x, float)
    diff = difference if difference is not None else np.subtract
    steps = np.maximum(rel_step * np.abs(x), min_step)
    cols = []
    for i, step in enumerate(steps):
        dx = np.zeros_like(x)
        dx[i] = step
        cols.append(np.asarray(diff(fun(x + dx), fun(x - dx)), float) / (2.0 * step))
    return np.stack(cols, axis=-1)


class DynamicsBase:
    """Mix-in for a dynamics model that implements ``propagate`` only.

    Gives ``propagate_many`` by looping and ``propagate_stm`` by central differences
    of ``propagate`` (re-propagation, as Moreno Villa 2018 §6.2.3 does). Override both
    when something faster (vectorised flow, variational equations) exists.
    """

    n: int
    stm_rel_step = 1e-5

    def propagate(self, x, t0: float, t1: float) -> np.ndarray:  # pragma: no cover - abstract
        raise NotImplementedError

    def propagate_stm(self, x, t0: float, t1: float):
        x1 = self.propagate(x, t0, t1)
        phi = numerical_jacobian(lambda y: self.propagate(y, t0, t1), x, self.stm_rel_step)
        return x1, phi

    def propagate_many(self, X, t0: float, t1: float) -> np.ndarray:
        return np.array([self.propagate(x, t0, t1) for x in np.asarray(X, float)])


class MeasurementBase:
    """Mix-in for a measurement model that implements ``h`` only.

    Gives ``h_many`` by looping, ``residual = z - z_hat`` (override it for angles) and
    a central-difference ``jacobian`` that differences through ``residual``.
    """

    m: int
    jacobian_rel_step = 1e-5

    def h(self, x) -> np.ndarray:  # pragma: no cover - abstract
        raise NotImplementedError

    def h_many(self, X) -> np.ndarray:
        return np.array([self.h(x) for x in np.asarray(X, float)]).reshape(len(X), self.m)

    def residual(self, z, z_hat) -> np.ndarray:
        return np.asarray(z, float) - np.asarray(z_hat, float)

    def jacobian(self, x) -> np.ndarray:
        return numerical_jacobian(self.h, x, self.jacobian_rel_step, difference=self.residual)


class LinearDynamics(DynamicsBase):
    """x(t1) = F(t1 - t0) x(t0) (+ optional constant input), with the exact STM.

    F: either a fixed (n, n) transition matrix (used whatever dt is) or a callable
    ``F(dt) -> (n, n)`` (dt = t1 - t0 in s). ``offset(dt) -> (n,)`` adds a known input
    (e.g. a commanded velocity change). :meth:`from_rate_matrix` builds F(dt) = expm(A dt).
    """

    def __init__(self, F: Union[np.ndarray, Callable[[float], np.ndarray]],
                 offset: Callable[[float], np.ndarray] | None = None):
        if callable(F):
            self._F_of_dt = F
            self.n = int(np.asarray(F(0.0)).shape[0])
        else:
            F = np.array(F, float)
            if F.ndim != 2 or F.shape[0] != F.shape[1]:
                raise ValueError(f"F must be square, got shape {F.shape}")
            self._F_of_dt = lambda dt, _F=F: _F
            self.n = F.shape[0]
        self._offset = offset

    @classmethod
    def from_rate_matrix(cls, A, offset=None) -> "LinearDynamics":
        """Continuous linear system x' = A x; transition F(dt) = expm(A dt)."""
        A = np.array(A, float)
        return cls(lambda dt: expm(A * dt), offset)

    def transition(self, t0: float, t1: float) -> np.ndarray:
        return np.asarray(self._F_of_dt(t1 - t0), float)

    def _add_offset(self, y, t0, t1):
        return y if self._offset is None else y + np.asarray(self._offset(t1 - t0), float)

    def propagate(self, x, t0, t1):
        return self._add_offset(self.transition(t0, t1) @ np.asarray(x, float), t0, t1)

    def propagate_stm(self, x, t0, t1):
        F = self.transition(t0, t1)
        return self._add_offset(F @ np.asarray(x, float), t0, t1), F

    def propagate_many(self, X, t0, t1):
        return self._add_offset(np.asarray(X, float) @ self.transition(t0, t1).T, t0, t1)


class LinearMeasurement(MeasurementBase):
    """z = H x + v; H (m, n)."""

    def __init__(self, H):
        self.H = np.atleast_2d(np.array(H, float))
        self.m = self.H.shape[0]

    def h(self, x):
        return self.H @ np.asarray(x, float)

    def jacobian(self, x):
        return self.H

    def h_many(self, X):
        return np.asarray(X, float) @ self.H.T
