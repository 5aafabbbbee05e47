"""Camera centroid angles and LIDAR surface range on a rotating tri-axial ellipsoid.

Vetrisano (2016) §3.12.1-3.12.2 and §4.2.1 (notes ``vetrisano_2016_filters_formation_ablation.md``
§3.1-3.2, §3.7, §8 item 4). Frames: positions in the asteroid Hill frame
(:mod:`gnc_nodes.models.hill`), m; the body frame is r_Hill = R(t) r_body with
R(t) = :func:`gnc_nodes.models.hill.body_rotation`. Angles in rad.

Truth side (:class:`CentroidLidarSensor`):

* feature points drawn at random, uniformly by area, on the ellipsoid surface (Eq. 119;
  seeded; the thesis gives no feature count: default 1000);
* visible features: those facing the spacecraft, (p − r_sc)·n̂(p) < 0. No illumination
  model, as in the thesis ("each spacecraft sees the whole visible surface");
* pinhole camera pointed at the asteroid's centre of mass (Ch. 4.2: "z_c ... directed to the
  centre of the asteroid"); the visible features are projected (Eq. 127/139), their image
  plane mean is the centroid, and the centroid's line of sight ℓ̂ (back-projected, Hill axes)
  is reported as the Ch. 4 "version 2" angles (Eq. 143 with the camera axes aligned to Hill,
  §4.2 "spacecraft coordinate system aligned with the Hill frame"):
  azimuth φ = atan2(ℓ_y, ℓ_x), elevation θ = atan2(ℓ_z, sqrt(ℓ_x² + ℓ_y²)) above the x-y
  plane (version 1, Eq. 128, measures θ from the image plane instead);
* LIDAR range to the surface point along the centroid direction, Eq. 130: the near root of
  the ray-ellipsoid intersection (:meth:`gnc_nodes.models.shape.Ellipsoid.ray_cast`), not
  the distance to the centre of mass;
* white noise plus constant biases (Table 15 / §3.12.3 values, see :class:`SensorErrors`).

Filter side (:class:`RangeAnglesModel`, the estimator's MeasurementModel): as in the thesis
(§4.2.1, "the centroid of the asteroid identifies the position of the centre of mass") the
angles are those of the line of sight to the centre of mass, ℓ̂ = −r/|r|; the range is the
distance along that line to the known, rotating ellipsoid surface, |r| − R_s(r̂) with
R_s(û) = (ûᵀ E û)^(−1/2) (exact for a ray aimed at the centre). The centroid-vs-CoM offset
and the range geometry it causes are therefore unmodelled errors of the filter, as in the
thesis.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gnc_nodes.models.hill import APOPHIS, body_rotation
from gnc_nodes.models.shape import Ellipsoid

__all__ = ["sample_surface_points", "line_of_sight_angles", "wrap_angle", "SensorErrors",
           "TABLE12_ERRORS", "TABLE15_ERRORS", "CentroidLidarSensor", "RangeAnglesModel",
           "apophis_ellipsoid"]


def wrap_angle(angle):
    """Angle(s) wrapped to [−π, π) [rad]."""
    return (np.asarray(angle, dtype=float) + np.pi) % (2.0 * np.pi) - np.pi


def sample_surface_points(ellipsoid, count, rng):
    """count (N, 3) points uniform by area on the ellipsoid surface, body frame [m].

    Directions s uniform on the unit sphere map to p = diag(a, b, c) s; the map's area
    scale sqrt((bc s_x)² + (ac s_y)² + (ab s_z)²) is corrected by rejection sampling.
    rng: numpy Generator.
    """
    a, b, c = ellipsoid.semi_axes
    scale_max = max(b * c, a * c, a * b)
    out = []
    n_have = 0
    while n_have < count:
        s = rng.standard_normal((2 * count, 3))
        s /= np.linalg.norm(s, axis=1)[:, None]
        scale = np.sqrt((b * c * s[:, 0])**2 + (a * c * s[:, 1])**2 + (a * b * s[:, 2])**2)
        keep = rng.random(len(s)) < scale / scale_max
        out.append(s[keep] * ellipsoid.semi_axes)
        n_have += int(keep.sum())
    return np.concatenate(out)[:count]


def line_of_sight_angles(los):
    """(azimuth, elevation) [rad] of direction(s) los (3,) or (k, 3), Hill axes.

    azimuth = atan2(ℓ_y, ℓ_x) ∈ [−π, π]; elevation = atan2(ℓ_z, sqrt(ℓ_x² + ℓ_y²)) ∈ [−π/2, π/2]
    (Eq. 143 with [u p, v p] = f [ℓ_y/ℓ_x, ℓ_z/ℓ_x], written with atan2).
    """
    los = np.asarray(los, dtype=float)
    return (np.arctan2(los[..., 1], los[..., 0]),
            np.arctan2(los[..., 2], np.hypot(los[..., 0], los[..., 1])))


@dataclass(frozen=True)
class SensorErrors:
    """1σ white noise and constant biases of [range, azimuth, elevation] (m, rad, rad)."""

    range_sigma_m: float
    range_bias_m: float
    angle_sigma_rad: float
    angle_bias_rad: float

    @property
    def sigmas(self):
        """(3,) 1σ of [range m, azimuth rad, elevation rad]."""
        return np.array([self.range_sigma_m, self.angle_sigma_rad, self.angle_sigma_rad])

    @property
    def biases(self):
        """(3,) constant biases added by the truth sensor."""
        return np.array([self.range_bias_m, self.angle_bias_rad, self.angle_bias_rad])

    def nominal_covariance(self):
        """R = diag(σ²) (3, 3): the filter's nominal measurement covariance (biases not in R)."""
        return np.diag(self.sigmas**2)


#: Single spacecraft at Apophis, Ch. 3.12.3 text (notes §2.10 / §3.7): LIDAR 10 m + 1 m bias,
#: camera 1e-3 rad per angle + 0.5e-3 rad bias.
TABLE12_ERRORS = SensorErrors(10.0, 1.0, 1e-3, 0.5e-3)
#: Table 15 close-proximity sensors (Ch. 4): camera 2.6e-3 deg + 5e-4 deg bias, LIDAR 10 m
#: (worst case 50 m) + 1 m bias.
TABLE15_ERRORS = SensorErrors(10.0, 1.0, np.deg2rad(2.6e-3), np.deg2rad(5e-4))


class CentroidLidarSensor:
    """Truth camera + LIDAR: [surface range, azimuth, elevation] of the visible-feature centroid.

    ellipsoid: :class:`gnc_nodes.models.shape.Ellipsoid` (body frame, m); features_body
    (N, 3) surface points [m] (default: 1000 drawn with ``rng``); spin_rate_rad_s and
    spin_angle_at_epoch_rad define R(t) as in :func:`gnc_nodes.models.hill.body_rotation`;
    errors: :class:`SensorErrors` (biases are constant, noise white).
    """

    def __init__(self, ellipsoid, spin_rate_rad_s, errors=TABLE12_ERRORS, features_body=None,
                 feature_count=1000, rng=None, spin_angle_at_epoch_rad=0.0):
        self.ellipsoid = ellipsoid
        self.spin_rate = float(spin_rate_rad_s)
        self.spin_angle0 = float(spin_angle_at_epoch_rad)
        self.errors = errors
        if features_body is None:
            rng = np.random.default_rng(0) if rng is None else rng
            features_body = sample_surface_points(ellipsoid, feature_count, rng)
        self.features_body = np.asarray(features_body, dtype=float)
        self.normals_body = ellipsoid.surface_normal(self.features_body)

    def rotation(self, t):
        """R(t): r_Hill = R r_body."""
        return body_rotation(self.spin_rate, t, self.spin_angle0)

    def visible_mask(self, t, r_sc):
        """bool (N,): features facing the spacecraft, (p − r_sc)·n̂ < 0 (no illumination)."""
        r_body = self.rotation(t).T @ np.asarray(r_sc, dtype=float)
        return np.einsum("ij,ij->i", self.features_body - r_body, self.normals_body) < 0.0

    def centroid_direction(self, t, r_sc):
        """Unit line of sight (3,) Hill, from the spacecraft through the image centroid.

        Pinhole camera with boresight b̂ toward the centre of mass; image coordinates
        (u, v) = f (d·ê1, d·ê2)/(d·b̂) of each visible feature d = p − r_sc; the mean
        (ū, v̄) back-projects to ℓ ∝ b̂ + (ū ê1 + v̄ ê2)/f (f cancels).
        """
        rot = self.rotation(t)
        r_body = rot.T @ np.asarray(r_sc, dtype=float)
        d = self.features_body - r_body
        visible = np.einsum("ij,ij->i", d, self.normals_body) < 0.0
        if not np.any(visible):
            raise ValueError("no feature is visible (spacecraft inside the body?)")
        d = d[visible]
        bore = -r_body / np.linalg.norm(r_body)
        helper = np.array([0.0, 0.0, 1.0]) if abs(bore[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
        e1 = np.cross(helper, bore)
        e1 /= np.linalg.norm(e1)
        e2 = np.cross(bore, e1)
        depth = d @ bore
        u_mean = np.mean((d @ e1) / depth)
        v_mean = np.mean((d @ e2) / depth)
        los_body = bore + u_mean * e1 + v_mean * e2
        return rot @ (los_body / np.linalg.norm(los_body))

    def true_measurement(self, t, r_sc):
        """Noise-free [range to the surface point along the centroid direction m, az, el] (3,)."""
        r_sc = np.asarray(r_sc, dtype=float)
        los = self.centroid_direction(t, r_sc)
        rot = self.rotation(t)
        range_m, _ = self.ellipsoid.ray_cast(rot.T @ r_sc, rot.T @ los)
        if not np.isfinite(range_m):   # ray grazes past the limb: fall back to the CoM direction
            range_m = float(self.ellipsoid.radial_altitude(rot.T @ r_sc))
        az, el = line_of_sight_angles(los)
        return np.array([range_m, az, el])

    def measure(self, t, r_sc, rng):
        """true_measurement + biases + N(0, σ²) noise; azimuth wrapped to [−π, π)."""
        z = self.true_measurement(t, r_sc) + self.errors.biases + self.errors.sigmas * rng.standard_normal(3)
        z[1] = wrap_angle(z[1])
        return z


class RangeAnglesModel:
    """Filter measurement model h(x) = [surface range along the CoM direction, az, el] at time t.

    ellipsoid (body frame), spin_rate_rad_s and time_s fix the body orientation R(t) used for
    the range; state x = [r (m, Hill), v (m/s)] (n = 6); m = 3. The line of sight is
    ℓ = −r (spacecraft to centre of mass). Satisfies the estimators' MeasurementModel protocol
    (h, jacobian, h_many, residual).
    """

    m = 3

    def __init__(self, ellipsoid, spin_rate_rad_s, time_s, spin_angle_at_epoch_rad=0.0):
        self.ellipsoid = ellipsoid
        self.time_s = float(time_s)
        rot = body_rotation(spin_rate_rad_s, time_s, spin_angle_at_epoch_rad)
        self._shape_matrix = rot @ np.diag(1.0 / ellipsoid.semi_axes**2) @ rot.T   # E in Hill axes

    def h_many(self, states):
        """(k, 6) -> (k, 3) predicted [range m, azimuth rad, elevation rad]."""
        r = np.asarray(states, dtype=float)[:, :3]
        dist = np.linalg.norm(r, axis=1)
        u = r / dist[:, None]
        surface_radius = 1.0 / np.sqrt(np.einsum("ij,jk,ik->i", u, self._shape_matrix, u))
        az, el = line_of_sight_angles(-r)
        return np.stack([dist - surface_radius, az, el], axis=1)

    def h(self, x):
        """(6,) -> (3,)."""
        return self.h_many(np.asarray(x, dtype=float).reshape(1, -1))[0]

    def jacobian(self, x):
        """∂h/∂x (3, 6), analytic; zero in the velocity columns.

        range: ûᵀ + R_s³ (Eû)ᵀ (I − ûûᵀ)/|r|; angles of ℓ = −r: ∂az/∂r = (−y, x, 0)/ρ²,
        ∂el/∂r = (x z, y z, −ρ²)/(|r|² ρ), ρ² = x² + y².
        """
        r = np.asarray(x, dtype=float)[:3]
        dist = float(np.linalg.norm(r))
        u = r / dist
        eu = self._shape_matrix @ u
        surface_radius = 1.0 / np.sqrt(u @ eu)
        jac = np.zeros((3, 6))
        jac[0, :3] = u + surface_radius**3 * (eu - (eu @ u) * u) / dist
        rho2 = r[0]**2 + r[1]**2
        rho = np.sqrt(rho2)
        jac[1, :3] = np.array([-r[1], r[0], 0.0]) / rho2
        jac[2, :3] = np.array([r[0] * r[2], r[1] * r[2], -rho2]) / (dist**2 * rho)
        return jac

    def residual(self, z, z_hat):
        """z − ẑ with the azimuth difference wrapped to [−π, π); (3,) or (k, 3)."""
        res = np.asarray(z, dtype=float) - np.asarray(z_hat, dtype=float)
        res[..., 1] = wrap_angle(res[..., 1])
        return res


def apophis_ellipsoid():
    """Apophis as the Table 11 ellipsoid, semi-axes 191, 135, 95 m (body frame)."""
    return Ellipsoid(*APOPHIS.semi_axes_m)
