"""Burn execution errors (Gates model) and the accelerometer-measured ΔV (Takahashi 2022).

Notes ``takahashi_2022_autonomous_exploration.md`` §2.2-§2.3, §3.1 and check A7. Units: m/s,
s, m/s²/√Hz for a noise density. All random draws take a numpy Generator.

Truth side, what a thruster does with a commanded impulse (§6.2.1, ref. [82] Gates 1963):
:class:`GatesModel` adds a zero-mean Gaussian error whose covariance, in the frame of the
commanded ΔV (â along it), is

    Cov = (σ_fm² + σ_pm² |ΔV|²) â âᵀ + (σ_fp² + σ_pp² |ΔV|²) (I − â âᵀ),

with fixed / proportional magnitude errors σ_fm [m/s] / σ_pm [–] and fixed / proportional
pointing errors σ_fp [m/s per transverse axis] / σ_pp [rad per axis] (the linearised Gates
model). The thesis uses its spherical special case σ_fm = σ_fp = σ_c, σ_pm = σ_pp = σ_p:
σ_ctrl = √(σ_c² + (σ_p |ΔV|)²) on every axis (:meth:`GatesModel.spherical`; presets for each
scenario of notes §2.3 below). The burn time gets an independent N(0, σ_τ²) error, σ_τ = 60 s
(:func:`execute_burn`). A zero command fires nothing and has no error.

Flight side, what the accelerometers report (§5.1): the thrust acceleration integrated over the
burn, σ_a = σ_aH/√ΔT per sample (Eq. 5.8), σ_ΔV,meas = √T σ_aH over a burn of T s (Eq. 5.9):
0.1 mm/s nominal (T = 100 s, σ_aH = 1e-5). No DC acceleration is measured (accelerometer bias
drifts day to day). The burn time is known to σ_τ,meas = 60 s. The measured (ΔV_i, τ_i) is not
a measurement update: it enters the filter state as the a priori value of the (ΔV_i, τ_i)
elements (Eq. 5.17, App. D), :meth:`DvMeasurement.prior`. The TCO runs (Tab. 6.7) add a
Gates-style proportional knowledge error σ_p,meas (:attr:`DvMeter.proportional`).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["accel_sigma_m_s2", "dv_sigma_m_s", "integrate_accelerometer", "GatesModel",
           "GATES_APPROACH", "GATES_RL_LARGE", "GATES_RL_SMALL", "GATES_TCO",
           "GATES_RL_TRAINING", "SIGMA_TAU_S", "execute_burn", "DvMeasurement", "DvMeter",
           "NOMINAL_DV_METER", "TCO_DV_METER"]

#: Burn-time execution and knowledge error, both 60 s (§5.1, Tab. 6.7) [s].
SIGMA_TAU_S = 60.0

_I3 = np.eye(3)


# --------------------------------------------------------------------------- accelerometer
def accel_sigma_m_s2(noise_density, sample_interval_s):
    """σ_a = σ_aH √(1/ΔT) [m/s²] for one sample of interval ΔT [s] (Eq. 5.8)."""
    return noise_density / math.sqrt(sample_interval_s)


def dv_sigma_m_s(noise_density, burn_duration_s):
    """σ_ΔV,meas = √T σ_aH [m/s] per axis for a burn of T [s] (Eq. 5.9; A7: 100 s, 1e-5 → 1e-4)."""
    return math.sqrt(burn_duration_s) * noise_density


def integrate_accelerometer(accel_m_s2, sample_interval_s, noise_density, rng):
    """Measured ΔV = Σ (a_i + σ_a n_i) ΔT [m/s] from true samples a_i (N, 3) [m/s²] (Eqs. 5.8-5.9).

    White, uncorrelated sample noise (the thesis's assumption); rng: numpy Generator.
    """
    a = np.atleast_2d(np.asarray(accel_m_s2, float))
    noise = accel_sigma_m_s2(noise_density, sample_interval_s) * rng.standard_normal(a.shape)
    return (a + noise).sum(axis=0) * sample_interval_s


# --------------------------------------------------------------------------- execution error
@dataclass(frozen=True)
class GatesModel:
    """Linearised Gates (1963) execution error of an impulsive burn (see module docstring).

    fixed_magnitude_m_s σ_fm, proportional_magnitude σ_pm (fraction of |ΔV|),
    fixed_pointing_m_s σ_fp (per transverse axis), proportional_pointing_rad σ_pp (per axis).
    """

    fixed_magnitude_m_s: float = 0.0
    proportional_magnitude: float = 0.0
    fixed_pointing_m_s: float = 0.0
    proportional_pointing_rad: float = 0.0

    def __post_init__(self):
        if min(self.fixed_magnitude_m_s, self.proportional_magnitude,
               self.fixed_pointing_m_s, self.proportional_pointing_rad) < 0.0:
            raise ValueError(f"GatesModel sigmas must be >= 0, got {self}")

    @classmethod
    def spherical(cls, sigma_c_m_s: float, sigma_p: float = 0.0) -> "GatesModel":
        """Thesis form: isotropic σ_ctrl = √(σ_c² + (σ_p|ΔV|)²) on every axis (§6.2.1)."""
        return cls(sigma_c_m_s, sigma_p, sigma_c_m_s, sigma_p)

    def axis_sigmas(self, dv_norm_m_s):
        """(σ along the burn, σ per transverse axis) [m/s] for |ΔV| [m/s]."""
        along = math.hypot(self.fixed_magnitude_m_s, self.proportional_magnitude * dv_norm_m_s)
        across = math.hypot(self.fixed_pointing_m_s, self.proportional_pointing_rad * dv_norm_m_s)
        return along, across

    def covariance(self, dv_m_s) -> np.ndarray:
        """Error covariance (3, 3) [(m/s)²] for the commanded ΔV (3,); zeros for a zero command."""
        dv = np.asarray(dv_m_s, float)
        norm = float(np.linalg.norm(dv))
        if norm == 0.0:
            return np.zeros((3, 3))
        u = dv / norm
        along, across = self.axis_sigmas(norm)
        uu = np.outer(u, u)
        return along**2 * uu + across**2 * (_I3 - uu)

    def sample_error(self, dv_m_s, rng) -> np.ndarray:
        """One error draw (3,) [m/s] for each commanded ΔV, (3,) or (N, 3); rng: Generator."""
        dv = np.asarray(dv_m_s, float)
        rows = np.atleast_2d(dv)
        norms = np.linalg.norm(rows, axis=1)
        n = rng.standard_normal(rows.shape)
        along = np.hypot(self.fixed_magnitude_m_s, self.proportional_magnitude * norms)
        across = np.hypot(self.fixed_pointing_m_s, self.proportional_pointing_rad * norms)
        with np.errstate(invalid="ignore", divide="ignore"):
            u = np.where(norms[:, None] > 0.0, rows / norms[:, None], 0.0)
        n_along = np.sum(n * u, axis=1)
        err = across[:, None] * (n - n_along[:, None] * u) + (along * n_along)[:, None] * u
        err[norms == 0.0] = 0.0
        return err[0] if dv.ndim == 1 else err

    def execute(self, dv_m_s, rng) -> np.ndarray:
        """Executed ΔV = commanded + :meth:`sample_error` [m/s]."""
        return np.asarray(dv_m_s, float) + self.sample_error(dv_m_s, rng)


#: Scenario settings of notes §2.3 (σ_c [m/s], σ_p).
GATES_APPROACH = GatesModel.spherical(1e-3, 0.0)        # approach, event-driven hovering
GATES_RL_LARGE = GatesModel.spherical(1e-3, 0.05)       # RL end-to-end, "large"
GATES_RL_SMALL = GatesModel.spherical(1e-4, 0.017)      # RL end-to-end, "small"
GATES_TCO = GatesModel.spherical(1e-4, 0.01)            # TCO, Tab. 6.7
GATES_RL_TRAINING = GatesModel.spherical(0.0, 0.05)     # RL training: 0.05 |ΔV| only


def execute_burn(dv_cmd_m_s, tau_cmd_s, gates: GatesModel, rng, sigma_tau_s=SIGMA_TAU_S):
    """Truth: (executed ΔV (3,) [m/s], actual burn time [s]) of a commanded impulsive burn.

    ΔV from :meth:`GatesModel.execute`; time τ_cmd + σ_τ N(0, 1) (σ_τ = 60 s, §5.1, Tab. 6.7).
    """
    dv = gates.execute(dv_cmd_m_s, rng)
    return dv, float(tau_cmd_s) + sigma_tau_s * float(rng.standard_normal())


# --------------------------------------------------------------------------- ΔV meter
@dataclass(frozen=True)
class DvMeasurement:
    """Measured burn: ΔV (3,) [m/s], burn time [s], and their 1σ knowledge."""

    dv_m_s: np.ndarray
    tau_s: float
    dv_covariance: np.ndarray
    sigma_tau_s: float

    def prior(self):
        """A priori (x (4,), P (4, 4)) of the state's [ΔV_i (3), τ_i] slot (Eq. 5.17, App. D)."""
        x = np.append(self.dv_m_s, self.tau_s)
        P = np.zeros((4, 4))
        P[:3, :3] = self.dv_covariance
        P[3, 3] = self.sigma_tau_s**2
        return x, P


@dataclass(frozen=True)
class DvMeter:
    """Accelerometers integrated over each burn, plus the burn-time knowledge.

    sigma_dv_m_s: per-axis σ_ΔV,meas [m/s] (Eq. 5.9; 0.1 mm/s nominal); proportional:
    Gates-style σ_p,meas [–] (0.01 in the TCO runs, Tab. 6.7; 0 otherwise); sigma_tau_s:
    σ_τ,meas [s] (60 s).
    """

    sigma_dv_m_s: float = 1e-4
    proportional: float = 0.0
    sigma_tau_s: float = SIGMA_TAU_S

    def __post_init__(self):
        if min(self.sigma_dv_m_s, self.proportional, self.sigma_tau_s) < 0.0:
            raise ValueError(f"DvMeter sigmas must be >= 0, got {self}")

    @classmethod
    def from_noise_density(cls, noise_density, burn_duration_s, **kw) -> "DvMeter":
        """σ_ΔV,meas = √T σ_aH (Eq. 5.9) for a burn of T s and density σ_aH [m/s²/√Hz]."""
        return cls(dv_sigma_m_s(noise_density, burn_duration_s), **kw)

    def covariance(self, dv_m_s) -> np.ndarray:
        """Knowledge covariance (3, 3) [(m/s)²] of a measured ΔV (3,); σ_ΔV² I with no
        proportional term (a zero ΔV keeps its σ_ΔV: the meter still reads noise)."""
        dv_norm = float(np.linalg.norm(dv_m_s))
        return (self.sigma_dv_m_s**2 + (self.proportional * dv_norm) ** 2) * _I3

    def measure(self, dv_true_m_s, tau_true_s, rng) -> DvMeasurement:
        """Noisy reading of an executed burn; its covariance is evaluated at the measured ΔV.

        ΔV: true + N(0, (σ_ΔV² + σ_p²|ΔV_true|²) I); τ: true + σ_τ N(0, 1). rng: Generator.
        """
        dv_true = np.asarray(dv_true_m_s, float)
        sigma = math.sqrt(self.covariance(dv_true)[0, 0])
        dv = dv_true + sigma * rng.standard_normal(3)
        tau = float(tau_true_s) + self.sigma_tau_s * float(rng.standard_normal())
        return DvMeasurement(dv, tau, self.covariance(dv), self.sigma_tau_s)


#: Nominal meter (σ_ΔV,meas = 0.1 mm/s, σ_τ,meas = 60 s) and the TCO one (Tab. 6.7).
NOMINAL_DV_METER = DvMeter()
TCO_DV_METER = DvMeter(1e-4, 0.01)
