"""Measurement models: altimeter (Broschart Eqs. 2.38-2.42, 2.46) and optical unit vector (§2.4.3)."""
import numpy as np
import pytest

from gnc_nodes.models import measurements as meas
from gnc_nodes.models.shape import Ellipsoid, make_ellipsoid_mesh

ELL = Ellipsoid(535.0, 294.0, 209.0)


def _ellipsoid_range_closed_form(r, s, axes):
    """Eq. 2.40 written out independently: near root of (sEs) h^2 + 2 (sEr) h + (rEr - 1) = 0."""
    w = 1.0 / np.asarray(axes) ** 2
    qa, qb, qc = np.sum(s * s * w), np.sum(s * r * w), np.sum(r * r * w) - 1.0
    return (-qb - np.sqrt(qb * qb - qa * qc)) / qa


def _random_rays(rng, n, shape_axes=(535.0, 294.0, 209.0)):
    """Positions 150-400 m above the ellipsoid looking roughly toward the centre (hits guaranteed)."""
    u = rng.normal(size=(n, 3))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    r = u * (np.max(shape_axes) + rng.uniform(150, 400, size=(n, 1)))
    s = -u + 0.05 * rng.normal(size=(n, 3))
    s /= np.linalg.norm(s, axis=1, keepdims=True)
    return r, s


def test_altimeter_range_matches_eq_2_40():
    """Eq. 2.40 closed form; tolerance 1e-9 m (same formula, float round-off only)."""
    rng = np.random.default_rng(0)
    r, s = _random_rays(rng, 20)
    h = meas.altimeter_range(ELL, r, s)
    expected = [_ellipsoid_range_closed_form(ri, si, ELL.semi_axes) for ri, si in zip(r, s)]
    np.testing.assert_allclose(h, expected, atol=1e-9)
    # Single position and fixed boresight give a scalar.
    assert isinstance(meas.altimeter_range(ELL, r[0], s[0]), float)
    # A beam pointing away from the body misses: NaN.
    assert np.isnan(meas.altimeter_range(ELL, np.array([900.0, 0, 0]), np.array([1.0, 0, 0])))


@pytest.mark.parametrize("shape", [ELL, make_ellipsoid_mesh(535.0, 294.0, 209.0, 24, 48)],
                         ids=["ellipsoid", "polyhedron"])
def test_altimeter_jacobian_vs_finite_differences(shape):
    """dh/dr = -n/(n.s) (Eqs. 2.41-2.42) vs central differences, step 1e-3 m.

    Exact first derivative for a smooth surface and for a facet interior, so the
    difference is truncation O(step^2) plus round-off: tolerance 1e-6 (relative to |dh/dr| ~ 1).
    """
    rng = np.random.default_rng(1)
    r, s = _random_rays(rng, 10)
    h, n = meas.altimeter_range_normal(shape, r, s)
    jac = meas.altimeter_jacobian(h, n, s)
    step = 1e-3
    for k in range(3):
        dr = np.zeros(3)
        dr[k] = step
        fd = (meas.altimeter_range(shape, r + dr, s) - meas.altimeter_range(shape, r - dr, s)) / (2 * step)
        np.testing.assert_allclose(jac[:, k], fd, atol=1e-6)
    # Scalar call and NaN propagation on a miss.
    np.testing.assert_allclose(meas.altimeter_jacobian(h[0], n[0], s[0]), jac[0])
    assert np.all(np.isnan(meas.altimeter_jacobian(np.nan, n[0], s[0])))


def test_altimeter_predict_uses_cached_cast_on_polyhedra():
    """altimeter_predict (shape.ray_cast_cached: scalar Eq. 2.40 for the ellipsoid, face hints for a
    mesh) equals the batch ray cast to 1e-9 m / 1e-12 in the normal, and misses give NaN."""
    rng = np.random.default_rng(2)
    r, s = _random_rays(rng, 5)
    mesh = make_ellipsoid_mesh(535.0, 294.0, 209.0, 16, 32)
    for shape in (ELL, mesh):
        hint = None
        for ri, si in zip(r, s):
            h, n, hint = meas.altimeter_predict(shape, ri, si, hint)
            h_ref, n_ref = meas.altimeter_range_normal(shape, ri, si)
            assert h == pytest.approx(h_ref, abs=1e-9)
            np.testing.assert_allclose(n, n_ref, atol=1e-12)
        # Misses: beam pointing away, and origin inside the body (near root behind the origin).
        for r_miss in (np.array([900.0, 0, 0]), np.array([10.0, 0, 0])):
            h, n, _ = meas.altimeter_predict(shape, r_miss, np.array([1.0, 0, 0]))
            assert np.isnan(h) and np.all(np.isnan(n))


def test_altitude_rate_vs_finite_differences():
    """h_dot = -(v.n)/(s.n) (Eq. 2.46) vs central difference of h(r + v t), dt 1e-2 s; tol 1e-7 m/s."""
    rng = np.random.default_rng(3)
    r, s = _random_rays(rng, 8)
    v = rng.normal(size=(8, 3)) * 0.05
    h, n = meas.altimeter_range_normal(ELL, r, s)
    dt = 1e-2
    fd = (meas.altimeter_range(ELL, r + v * dt, s) - meas.altimeter_range(ELL, r - v * dt, s)) / (2 * dt)
    np.testing.assert_allclose(meas.altitude_rate(v, n, s), fd, atol=1e-7)


def test_optical_direction_and_jacobian_vs_finite_differences():
    """d o/d r = (I - o o^T)/|r| vs central differences (step 1e-3 m at |r| ~ 500 m); tol 1e-10 /m."""
    rng = np.random.default_rng(4)
    r = rng.normal(size=(6, 3)) * 500.0
    u = meas.optical_direction(r)
    np.testing.assert_allclose(np.linalg.norm(u, axis=1), 1.0, atol=1e-15)
    jac = meas.optical_jacobian(r)
    step = 1e-3
    for k in range(3):
        dr = np.zeros(3)
        dr[k] = step
        fd = (meas.optical_direction(r + dr) - meas.optical_direction(r - dr)) / (2 * step)
        np.testing.assert_allclose(jac[:, :, k], fd, atol=1e-10)
    np.testing.assert_allclose(meas.optical_jacobian(r[0]), jac[0])


def test_tangent_basis_is_orthonormal_right_handed():
    """e1, e2 orthonormal, orthogonal to u and e1 x e2 = u (tolerance 1e-14), including axis-aligned u."""
    rng = np.random.default_rng(5)
    u = meas.optical_direction(np.vstack([rng.normal(size=(50, 3)), np.eye(3), -np.eye(3)]))
    E = meas.tangent_basis(u)
    gram = np.einsum("nij,nkj->nik", E, E)
    np.testing.assert_allclose(gram, np.broadcast_to(np.eye(2), gram.shape), atol=1e-14)
    np.testing.assert_allclose(np.einsum("nij,nj->ni", E, u), 0.0, atol=1e-14)
    np.testing.assert_allclose(np.cross(E[:, 0], E[:, 1]), u, atol=1e-14)
    # The scalar fast path builds the same basis as the vectorised one.
    for ui, Ei in zip(u, E):
        np.testing.assert_allclose(meas.tangent_basis(ui), Ei, atol=1e-15)


def test_optical_residual_jacobian_vs_finite_differences():
    """Residual of o(r + dr) about o(r) is basis @ dr / |r| to first order; central difference, step
    1e-2 m at 600 m, tolerance 1e-9 rad/m (the residual is odd in dr so the error is O(step^2))."""
    rng = np.random.default_rng(6)
    r = rng.normal(size=3) * 600.0
    u = meas.optical_direction(r)
    basis = meas.tangent_basis(u)
    H = basis / np.linalg.norm(r)
    step = 1e-2
    for k in range(3):
        dr = np.zeros(3)
        dr[k] = step
        yp, _ = meas.optical_residual(meas.optical_direction(r + dr), u, basis)
        ym, _ = meas.optical_residual(meas.optical_direction(r - dr), u, basis)
        np.testing.assert_allclose((yp - ym) / (2 * step), H[:, k], atol=1e-9)
    np.testing.assert_allclose(meas.optical_residual(u, u)[0], 0.0, atol=1e-16)


@pytest.mark.parametrize("sigma", [1e-3, 0.05])
def test_perturb_direction_noise_statistics(sigma):
    """Isotropic angular noise: per tangent axis mean 0 and std sigma.

    N = 200000 draws: mean within 5 sigma/sqrt(N), std within 1 % (sampling 1-sigma 0.16 %),
    axis correlation |rho| < 0.01 (sampling 1-sigma 0.002), mean squared angle / sigma^2 = 2
    (chi-square, 2 dof) within 2 %; outputs are unit vectors to 1e-14.
    """
    rng = np.random.default_rng(7)
    n = 200_000
    u0 = meas.optical_direction(np.array([300.0, -200.0, 150.0]))
    u = np.broadcast_to(u0, (n, 3))
    z = meas.perturb_direction(u, sigma, rng)
    np.testing.assert_allclose(np.linalg.norm(z, axis=1), 1.0, atol=1e-14)
    basis = meas.tangent_basis(u0)
    p = z @ basis.T
    ang = np.arccos(np.clip(z @ u0, -1.0, 1.0))
    y = p * (ang / np.linalg.norm(p, axis=1))[:, None]     # log-map coordinates
    assert np.all(np.abs(y.mean(axis=0)) < 5 * sigma / np.sqrt(n))
    np.testing.assert_allclose(y.std(axis=0), sigma, rtol=1e-2)
    assert abs(np.corrcoef(y.T)[0, 1]) < 1e-2
    assert np.mean(ang ** 2) / sigma ** 2 == pytest.approx(2.0, rel=2e-2)
    # Single vector in, single vector out; the residual routine recovers the drawn angles exactly.
    z1 = meas.perturb_direction(u0, sigma, np.random.default_rng(8))
    assert z1.shape == (3,)
    y1, _ = meas.optical_residual(z1, u0, basis)
    drawn = np.random.default_rng(8).standard_normal((1, 2))[0] * sigma
    np.testing.assert_allclose(y1, drawn, atol=1e-12)
