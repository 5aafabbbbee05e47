"""Tests of gnc_nodes.models.shape (Broschart 2006 §2.1, §2.4.1; notes §1.1-1.2, §3.1)."""
import numpy as np
import pytest

from gnc_nodes.models.shape import Ellipsoid, Polyhedron, load_obj, make_ellipsoid_mesh

CUBE_OBJ = """# unit cube, CCW outward
v 0 0 0
v 1 0 0
v 1 1 0
v 0 1 0
v 0 0 1
v 1 0 1
v 1 1 1
v 0 1 1
o cube
f 1 3 2
f 1 4 3
f 5 6 7
f 5 7 8
f 1 2 6
f 1 6 5
f 2 3 7
f 2 7 6
f 3 4 8
f 3 8 7
f 4 1 5
f 4/1 5/2 8/3
"""


def random_rotation(rng):
    q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    return q * np.sign(np.linalg.det(q))


def cube(tmp_path, text=CUBE_OBJ):
    p = tmp_path / "cube.obj"
    p.write_text(text)
    return p


# --------------------------------------------------------------------------- OBJ reading
def test_load_obj_cube(tmp_path):
    v, f = load_obj(cube(tmp_path))
    assert v.shape == (8, 3) and v.dtype == np.float64
    assert f.shape == (12, 3) and f.dtype == np.int64
    assert f.min() == 0 and f.max() == 7                      # 1-based -> 0-based, "i/t" form


def test_load_obj_relative_indices(tmp_path):
    text = CUBE_OBJ.replace("f 4/1 5/2 8/3", "f -5 -4 -1")   # 4, 5, 8 relative to 8 vertices
    _, f = load_obj(cube(tmp_path, text))
    assert f[-1].tolist() == [3, 4, 7]


@pytest.mark.parametrize("bad, line", [
    ("v 0 0 zero", 2), ("v 0 0", 2), ("f 1 2 3 4", 10), ("f 1 2 99", 10), ("f 1 2 x", 10), ("f 0 1 2", 10),
])
def test_load_obj_malformed_names_file_and_line(tmp_path, bad, line):
    lines = CUBE_OBJ.splitlines()
    lines[line - 1] = bad
    path = cube(tmp_path, "\n".join(lines) + "\n")
    with pytest.raises(ValueError) as exc:
        load_obj(path)
    assert f"{path}:{line}:" in str(exc.value)


def test_load_obj_missing_and_empty(tmp_path):
    missing = tmp_path / "nope.obj"
    with pytest.raises(FileNotFoundError, match="nope.obj"):
        load_obj(missing)
    with pytest.raises(ValueError, match="no vertices or no faces"):
        load_obj(cube(tmp_path, "# nothing\nv 0 0 0\n"))


def test_polyhedron_rejects_open_or_inconsistent_mesh(tmp_path):
    v, f = load_obj(cube(tmp_path))
    with pytest.raises(ValueError, match="not closed"):
        Polyhedron(v, f[:-1])                                 # hole
    flipped = f.copy()
    flipped[0] = flipped[0, ::-1]
    with pytest.raises(ValueError, match="not closed"):
        Polyhedron(v, flipped)                                # one inward face


# --------------------------------------------------------------------------- mass properties
def test_cube_mass_properties_exact(tmp_path):
    poly = Polyhedron.from_obj(cube(tmp_path))
    shifted = Polyhedron(poly.vertices + [3.0, -2.0, 5.0], poly.faces)
    # Exact values for the unit cube (tolerance: rounding, 1e-12).
    assert shifted.volume == pytest.approx(1.0, rel=1e-12)
    np.testing.assert_allclose(shifted.center_of_mass, [3.5, -1.5, 5.5], rtol=1e-12)
    np.testing.assert_allclose(shifted.inertia_tensor(), np.eye(3) / 6.0, atol=1e-12)
    assert len(poly.edges) == 18                              # E = 3F/2, each edge once


def test_ellipsoid_mesh_mass_properties():
    a, b, c = 300.0, 200.0, 120.0
    ell = Ellipsoid(a, b, c)
    coarse, fine = make_ellipsoid_mesh(a, b, c, 30, 60), make_ellipsoid_mesh(a, b, c, 60, 120)
    defect = [1.0 - m.volume / ell.volume for m in (coarse, fine)]
    # Inscribed mesh: volume below 4/3 pi abc by O((pi/n_lat)^2); 0.3 % at n_lat = 60 bound.
    assert 0.0 < defect[1] < 3e-3
    assert defect[0] / defect[1] == pytest.approx(4.0, rel=0.05)   # second-order convergence
    # Inertia (per unit density) vs V/5 diag(b²+c², a²+c², a²+b²): same relative order.
    np.testing.assert_allclose(np.diag(fine.inertia_tensor()), np.diag(ell.inertia_tensor),
                               rtol=2.5 * defect[1])
    np.testing.assert_allclose(fine.center_of_mass, 0.0, atol=1e-9 * a)   # symmetric mesh
    assert np.all(np.abs(fine.inertia_tensor() - np.diag(np.diag(fine.inertia_tensor())))
                  < 1e-12 * fine.inertia_tensor()[2, 2])


def test_principal_frame_recovers_axes(rng):
    a, b, c = 300.0, 200.0, 120.0
    mesh = make_ellipsoid_mesh(a, b, c, 24, 48)
    rot, shift = random_rotation(rng), np.array([40.0, -25.0, 10.0])
    moved = Polyhedron(mesh.vertices @ rot.T + shift, mesh.faces)   # v_old = R v + shift
    pf = moved.principal_frame()
    np.testing.assert_allclose(pf.origin, shift, atol=1e-9)
    assert np.linalg.det(pf.rotation) == pytest.approx(1.0, abs=1e-12)
    # Recovered axes equal the original ones up to sign (x = min inertia = a axis).
    np.testing.assert_allclose(np.abs(rot.T @ pf.rotation), np.eye(3), atol=1e-9)
    np.testing.assert_allclose(np.ptp(pf.polyhedron.vertices, axis=0), [2 * a, 2 * b, 2 * c], rtol=1e-9)
    assert pf.polyhedron.volume == pytest.approx(mesh.volume, rel=1e-12)
    np.testing.assert_allclose(pf.origin + pf.polyhedron.vertices @ pf.rotation.T, moved.vertices,
                               atol=1e-9)


def test_itokawa_principal_frame(itokawa_1622):
    inertia = itokawa_1622.inertia_tensor()
    moments = np.diag(inertia)
    assert np.all(np.diff(moments) > 0)                       # x min, z max (notes §0)
    assert np.max(np.abs(inertia - np.diag(moments))) < 1e-12 * moments[2]
    np.testing.assert_allclose(itokawa_1622.center_of_mass, 0.0, atol=1e-9)
    # README: volume 1.771e7 m³ (printed to 4 digits).
    assert itokawa_1622.volume == pytest.approx(1.771e7, rel=1e-3)


# --------------------------------------------------------------------------- inside tests
def test_contains_itokawa(itokawa_1622):
    pts = np.array([[0.0, 0.0, 0.0], [2000.0, 0.0, 0.0], [0.0, 0.0, 400.0], [150.0, 0.0, 0.0]])
    assert itokawa_1622.contains(pts).tolist() == [True, False, False, True]
    s = itokawa_1622.solid_angle_sum(pts)
    np.testing.assert_allclose(s[[0, 3]], 4 * np.pi, rtol=1e-12)      # Eq. 2.6: 4π inside
    np.testing.assert_allclose(s[[1, 2]], 0.0, atol=1e-12)            # 0 outside


def test_contains_mesh_matches_ellipsoid(rng):
    a, b, c = 300.0, 200.0, 120.0
    mesh, ell = make_ellipsoid_mesh(a, b, c, 40, 80), Ellipsoid(a, b, c)
    pts = rng.uniform(-1.2, 1.2, size=(2000, 3)) * [a, b, c]
    shape_fn = ell.shape_function(pts)
    pts = pts[np.abs(shape_fn) > 0.02]        # avoid the faceting band (sagitta < 0.4 % here)
    np.testing.assert_array_equal(mesh.contains(pts), ell.contains(pts))


# --------------------------------------------------------------------------- ellipsoid rays
def sphere_near_root(origins, dirs, radius):
    b = np.sum(origins * dirs, axis=1)
    disc = b * b - (np.sum(origins**2, axis=1) - radius**2)
    return -b - np.sqrt(disc)


def rays_at_sphere(rng, radius, n=200):
    origins = rng.normal(size=(n, 3))
    origins *= (rng.uniform(1.5, 6.0, n) * radius / np.linalg.norm(origins, axis=1))[:, None]
    targets = rng.normal(size=(n, 3))                          # inside the sphere: guaranteed hits
    targets *= (rng.uniform(0.0, 0.8, n) * radius / np.linalg.norm(targets, axis=1))[:, None]
    dirs = targets - origins
    return origins, dirs / np.linalg.norm(dirs, axis=1)[:, None]


def test_ellipsoid_sphere_ray_cast_analytic(rng):
    radius = 250.0
    origins, dirs = rays_at_sphere(rng, radius)
    h, n = Ellipsoid(radius, radius, radius).ray_cast(origins, dirs)
    expected = sphere_near_root(origins, dirs, radius)
    np.testing.assert_allclose(h, expected, rtol=1e-12)       # exact quadratic (Eq. 2.40)
    np.testing.assert_allclose(n, (origins + h[:, None] * dirs) / radius, atol=1e-12)


def test_ellipsoid_ray_cast_triaxial_and_misses():
    ell = Ellipsoid(300.0, 200.0, 100.0)
    origins = np.array([[900.0, 0, 0], [0, 500.0, 0], [0, 0, 400.0],       # nadir hits
                        [900.0, 0, 0],                                     # pointing away
                        [900.0, 0, 0],                                     # passes beside
                        [10.0, 20.0, 5.0]])                                # inside the body
    dirs = np.array([[-1.0, 0, 0], [0, -1.0, 0], [0, 0, -1.0], [1.0, 0, 0], [0, 1.0, 0], [1.0, 0, 0]])
    h, n = ell.ray_cast(origins, dirs)
    np.testing.assert_allclose(h[:3], [600.0, 300.0, 300.0], rtol=1e-14)
    np.testing.assert_allclose(n[:3], -dirs[:3], atol=1e-15)
    assert np.all(np.isnan(h[3:])) and np.all(np.isnan(n[3:]))
    h1, n1 = ell.ray_cast(origins[0], dirs[0])                # single (3,) ray
    assert h1 == pytest.approx(600.0) and n1.shape == (3,)


def test_ellipsoid_ray_cast_general_hit_on_surface(rng):
    ell = Ellipsoid(300.0, 200.0, 100.0)
    origins, dirs = rays_at_sphere(rng, 300.0)
    dirs = dirs + rng.normal(size=dirs.shape) * 0.05
    dirs /= np.linalg.norm(dirs, axis=1)[:, None]
    h, n = ell.ray_cast(origins, dirs)
    hit = ~np.isnan(h)
    p = origins[hit] + h[hit, None] * dirs[hit]
    np.testing.assert_allclose(ell.shape_function(p), 0.0, atol=1e-12)   # on the surface (Eq. 2.1)
    np.testing.assert_allclose(n[hit], ell.surface_normal(p), atol=1e-12)  # Eq. 2.3
    assert np.all(np.sum(n[hit] * dirs[hit], axis=1) <= 0.0)              # near side
    assert np.all(ell.radial_altitude(origins) > 0)


def test_ellipsoid_ray_cast_cached_equals_ray_cast(rng):
    """Scalar single-ray cast == batch Eq. 2.40 on random rays: hits (face 0) and misses (face -1,
    NaN) at the same rays, ranges and normals equal to rounding; the face hint is ignored."""
    ell = Ellipsoid(300.0, 200.0, 100.0)
    origins = rng.normal(size=(400, 3)) * [500.0, 400.0, 300.0]
    origins[:20] *= 0.05                                      # some origins inside the body
    dirs = rng.normal(size=(400, 3))
    dirs /= np.linalg.norm(dirs, axis=1)[:, None]
    towards = rng.uniform(size=400) < 0.5                     # half aimed near the centre: hits
    aim = -origins + rng.normal(size=(400, 3)) * 100.0
    dirs[towards] = (aim / np.linalg.norm(aim, axis=1)[:, None])[towards]
    h_ref, n_ref = ell.ray_cast(origins, dirs)
    hit_ref = ~np.isnan(h_ref)
    assert 100 < hit_ref.sum() < 300                          # both cases well represented
    for i in range(len(origins)):
        for hint in (None, 0, 7):
            h, n, face = ell.ray_cast_cached(origins[i], dirs[i], hint)
            if hit_ref[i]:
                assert face == 0
                assert h == pytest.approx(h_ref[i], rel=1e-12)
                np.testing.assert_allclose(n, n_ref[i], rtol=0, atol=1e-12)
            else:
                assert face == -1 and np.isnan(h) and np.all(np.isnan(n))
    h, n, face = ell.ray_cast_cached([900.0, 0, 0], (-1.0, 0, 0))    # array-likes accepted
    assert h == pytest.approx(600.0, rel=1e-14) and face == 0 and n.shape == (3,)


# --------------------------------------------------------------------------- polyhedron rays
def test_polyhedron_sphere_mesh_ray_cast(rng):
    radius = 250.0
    mesh = make_ellipsoid_mesh(radius, radius, radius, 60, 120)
    origins, dirs = rays_at_sphere(rng, radius)
    h, n = mesh.ray_cast(origins, dirs)
    exact = sphere_near_root(origins, dirs, radius)
    p_exact = origins + exact[:, None] * dirs
    cos_inc = -np.sum(dirs * p_exact / radius, axis=1)
    gap = radius - mesh.face_offsets.min()                   # max sphere-to-facet distance
    # Inscribed mesh: the facet lies between the sphere and `gap` below it along the
    # normal, so the range exceeds the exact one by at most gap / cos(incidence).
    assert np.all(h >= exact - 1e-9)
    assert np.all(h <= exact + gap / cos_inc + 1e-9)
    # Facet normals deviate from the sphere normal by at most the facet's angular size.
    ang = np.arccos(np.clip(np.sum(n * p_exact / radius, axis=1), -1, 1))
    assert np.max(ang) < 2.0 * np.pi / 60


def test_polyhedron_misses_inside_and_away():
    mesh = make_ellipsoid_mesh(250.0, 250.0, 250.0, 20, 40)
    origins = np.array([[1000.0, 0, 0], [1000.0, 0, 0], [0, 0, 0], [1000.0, 400.0, 0]])
    dirs = np.array([[1.0, 0, 0], [0, 0, 1.0], [0, 1.0, 0], [-1.0, 0, 0]])
    h, n = mesh.ray_cast(origins, dirs)
    assert np.all(np.isnan(h)) and np.all(np.isnan(n))       # away, beside, inside (convex), miss
    r, nn, face = mesh.ray_cast_cached(origins[2], dirs[2], 0)
    assert np.isnan(r) and np.all(np.isnan(nn)) and face == -1


def test_polyhedron_rays_through_vertices_do_not_leak():
    radius = 250.0
    mesh = make_ellipsoid_mesh(radius, radius, radius, 16, 32)
    v = mesh.vertices
    origins = 4.0 * v                                       # radial rays aimed exactly at vertices
    dirs = -v / np.linalg.norm(v, axis=1)[:, None]
    h, _ = mesh.ray_cast(origins, dirs)
    np.testing.assert_allclose(h, 3.0 * radius, rtol=1e-9)   # vertices lie on the sphere


@pytest.mark.parametrize("force_bvh", [False, True])
def test_ray_cast_cached_equals_full_cast_itokawa(itokawa_1622, rng, force_bvh):
    poly = Polyhedron(itokawa_1622.vertices, itokawa_1622.faces)
    if force_bvh:
        poly.BRUTE_FORCE_MAX_FACES = 0                        # exercise the BVH path
    origins = rng.normal(size=(300, 3))
    origins *= (rng.uniform(350.0, 3000.0, 300) / np.linalg.norm(origins, axis=1))[:, None]
    dirs = -origins + rng.normal(size=(300, 3)) * 150.0      # roughly nadir, some misses
    dirs /= np.linalg.norm(dirs, axis=1)[:, None]
    h_full, n_full = poly.ray_cast(origins, dirs)
    assert np.isnan(h_full).sum() > 10 and (~np.isnan(h_full)).sum() > 100
    _, faces = poly.ray_cast_faces(origins, dirs)
    for i in range(len(origins)):
        for hint in (None, -1, int(faces[i]), int(rng.integers(len(poly.faces)))):
            h, n, f = poly.ray_cast_cached(origins[i], dirs[i], hint)
            if np.isnan(h_full[i]):
                assert np.isnan(h) and f == -1
            else:
                # Same nearest facet; range equal to rounding (rtol 1e-12).
                assert h == pytest.approx(h_full[i], rel=1e-12)
                np.testing.assert_allclose(n, n_full[i], atol=1e-12)


def test_ray_cast_cached_bvh_on_large_mesh(rng):
    # A mesh above BRUTE_FORCE_MAX_FACES uses the hint + bounding-sphere path by default.
    mesh = make_ellipsoid_mesh(300.0, 200.0, 120.0, 40, 80)
    assert len(mesh.faces) > mesh.BRUTE_FORCE_MAX_FACES
    origins, _ = rays_at_sphere(rng, 300.0, n=100)               # 450-1800 m from the centre
    dirs = rng.normal(size=(100, 3)) * 30.0 - origins             # aim within ~100 m of it
    dirs /= np.linalg.norm(dirs, axis=1)[:, None]
    h_full, face_full = mesh.ray_cast_faces(origins, dirs)
    prev = None
    for i in range(len(origins)):
        h, _, f = mesh.ray_cast_cached(origins[i], dirs[i], prev)
        assert h == pytest.approx(h_full[i], rel=1e-12)               # all rays hit here
        assert f == face_full[i]
        prev = f


def test_parallel_bundle_cast_equals_brute_force():
    """The culled cast for parallel rays (one altimeter frame) gives exactly the brute-force hits."""
    from conftest import shape_path
    from gnc_nodes.models.shape import Polyhedron
    poly = Polyhedron.from_obj(str(shape_path("itokawa_1622.obj"))).principal_frame()[0]
    rng = np.random.default_rng(5)
    for _ in range(100):
        r0 = rng.standard_normal(3)
        r0 *= 450.0 / np.linalg.norm(r0)
        origins = r0 + 20.0 * rng.standard_normal((40, 3))
        s = -r0 / np.linalg.norm(r0) + 0.3 * rng.standard_normal(3)
        s /= np.linalg.norm(s)
        h_bundle, f_bundle = poly.ray_cast_faces(origins, np.tile(s, (40, 1)))
        h_all, f_all = poly._intersect_all(origins, np.tile(s, (40, 1)))
        hit = np.isfinite(h_all)
        np.testing.assert_array_equal(np.isfinite(h_bundle), hit)
        np.testing.assert_allclose(h_bundle[hit], h_all[hit], rtol=1e-12)
        np.testing.assert_array_equal(f_bundle[hit], f_all[hit])
