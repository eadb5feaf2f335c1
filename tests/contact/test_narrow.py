"""Midway-point narrow phase (seed Eqs. 12-13) against exact cases and an independent solve."""
from __future__ import annotations

import numpy as np
import pytest

from pardem.contact import narrow
from pardem.contact.api import ElementPairBatch
import narrow_reference as ref

IDENTITY = np.array([1.0, 0.0, 0.0, 0.0])


def sq(a, b, c, n1, n2):
    return np.array([a, a, b, b, c, c, n1, n2], dtype=float)


def solve(pi, oi, qi, pj, oj, qj, **options):
    batch = ElementPairBatch(np.atleast_2d(pi), np.atleast_2d(oi), np.atleast_2d(qi),
                             np.atleast_2d(pj), np.atleast_2d(oj), np.atleast_2d(qj), **options)
    return batch, batch.solve()


def axis_quat(axis, angle):
    axis = np.asarray(axis, float) / np.linalg.norm(axis)
    return np.concatenate([[np.cos(angle / 2)], np.sin(angle / 2) * axis])


def test_spheres_exact():
    rng = np.random.default_rng(1)
    for _ in range(20):
        ri, rj = rng.uniform(0.1, 2.0, 2)
        direction = rng.normal(size=3)
        direction /= np.linalg.norm(direction)
        d = (ri + rj) * rng.uniform(0.7, 1.3)
        oi = rng.normal(size=3)
        _, out = solve(sq(ri, ri, ri, 2, 2), oi, IDENTITY, sq(rj, rj, rj, 2, 2), oi + d * direction, IDENTITY)
        assert out["overlap"][0] == pytest.approx(ri + rj - d, abs=1e-14 * (ri + rj))
        np.testing.assert_allclose(out["normal"][0], direction, atol=1e-14)
        expected_point = oi + direction * 0.5 * (ri + d - rj)
        np.testing.assert_allclose(out["point"][0], expected_point, atol=1e-13)
        assert out["status"][0] == narrow.STATUS_CONVERGED


@pytest.mark.parametrize("n", [2.0, 3.0, 4.0, 6.5, 10.0])
@pytest.mark.parametrize("axis", [0, 1, 2])
def test_aligned_identical_superquadrics_face_to_face(n, axis):
    params = sq(1.0, 0.8, 0.6, n, n)
    a = params[2 * axis]
    for d in (2 * a - 1e-7, 2 * a - 0.01, 2 * a - 0.3 * a):
        oj = np.zeros(3)
        oj[axis] = d
        _, out = solve(params, np.zeros(3), IDENTITY, params, oj, IDENTITY)
        assert out["status"][0] == narrow.STATUS_CONVERGED
        assert out["overlap"][0] == pytest.approx(2 * a - d, rel=1e-9, abs=1e-15)
        np.testing.assert_allclose(out["normal"][0], np.eye(3)[axis], atol=1e-12)


@pytest.mark.parametrize("n1,n2", [(2, 2), (4, 4), (8, 3), (3.3, 7.7), (10, 10)])
def test_sphere_against_superquadric_principal_axis(n1, n2):
    r = 0.3
    params = sq(1.0, 0.7, 0.5, n1, n2)
    for axis in range(3):
        for sign in (1.0, -1.0):
            a = params[2 * axis]
            d = r + a - 0.02
            oj = np.zeros(3)
            oj[axis] = sign * d
            _, out = solve(params, np.zeros(3), IDENTITY, sq(r, r, r, 2, 2), oj, IDENTITY)
            assert out["status"][0] == narrow.STATUS_CONVERGED
            assert out["overlap"][0] == pytest.approx(r + a - d, rel=1e-9)
            np.testing.assert_allclose(out["normal"][0], sign * np.eye(3)[axis], atol=1e-10)


def random_pair(rng, n_range=(2.0, 10.0), identical=False, gap_fraction=(-0.3, -1e-6)):
    """Two random elements; j placed along a random direction at a distance from the
    reference touching distance (bisection on the reference is too slow here: scale the
    sum of bounding radii until the reference reports the wanted sign)."""
    def params():
        n1, n2 = rng.uniform(*n_range, 2)
        axes = rng.uniform(0.5, 1.5, 3)
        return sq(*axes, n1, n2)

    pi = params()
    pj = pi.copy() if identical else params()
    return pi, pj, ref.random_quaternion(rng), ref.random_quaternion(rng)


def reference_case(rng, pi, pj, qi, qj, depth):
    """Place j along a random direction so the reference overlap is about `depth` * size."""
    direction = rng.normal(size=3)
    direction /= np.linalg.norm(direction)
    size = min(ref.Element(pi, np.zeros(3), qi).equal_radius, ref.Element(pj, np.zeros(3), qj).equal_radius)
    d = 0.5 * (np.max(pi[:6]) + np.max(pj[:6]) + np.min(pi[:6]) + np.min(pj[:6]))
    # two secant steps on the reference overlap as a function of the distance
    for _ in range(3):
        overlap = ref.contact(ref.Element(pi, np.zeros(3), qi), ref.Element(pj, d * direction, qj))[0]
        d += overlap - depth * size
    e_i, e_j = ref.Element(pi, np.zeros(3), qi), ref.Element(pj, d * direction, qj)
    return d * direction, ref.contact(e_i, e_j)


@pytest.mark.parametrize("kind", ["ellipsoid", "identical_superquadric", "superquadric", "poly"])
def test_random_orientations_against_independent_reference(kind):
    rng = np.random.default_rng({"ellipsoid": 11, "identical_superquadric": 12, "superquadric": 13, "poly": 14}[kind])
    for case in range(6):
        if kind == "ellipsoid":
            pi, pj, qi, qj = random_pair(rng, n_range=(2.0, 2.0), identical=case % 2 == 0)
        elif kind == "identical_superquadric":
            pi, pj, qi, qj = random_pair(rng, n_range=(2.5, 8.0), identical=True)
        elif kind == "superquadric":
            pi, pj, qi, qj = random_pair(rng, n_range=(2.0, 6.0))
        else:
            pi, pj, qi, qj = random_pair(rng, n_range=(2.0, 5.0))
            pi[[1, 3, 5]] *= rng.uniform(0.6, 1.4, 3)
            pj[[1, 3, 5]] *= rng.uniform(0.6, 1.4, 3)
        depth = [0.1, 1e-3, 0.05, -0.05, 1e-6, 0.2][case]
        oj, (ov_ref, n_ref, point_ref, X_ref) = reference_case(rng, pi, pj, qi, qj, depth)
        _, out = solve(pi, np.zeros(3), qi, pj, oj, qj)
        assert out["status"][0] == narrow.STATUS_CONVERGED
        np.testing.assert_allclose(out["normal"][0], n_ref, atol=1e-7)
        if depth < 0:  # apart: the one-step separation estimate at X0 (no surface points)
            assert ov_ref <= out["overlap"][0] < 0
            assert out["overlap"][0] == pytest.approx(ov_ref, rel=2e-2)
            np.testing.assert_allclose(out["point"][0], X_ref, atol=1e-7)
            continue
        assert out["overlap"][0] == pytest.approx(ov_ref, rel=1e-6, abs=1e-12)
        np.testing.assert_allclose(out["point"][0], point_ref, atol=1e-7)


def test_symmetry_i_j_mirrors_j_i():
    rng = np.random.default_rng(5)
    for _ in range(10):
        pi, pj, qi, qj = random_pair(rng, n_range=(2.0, 9.0))
        oj = rng.normal(size=3)
        oj *= (0.8 * (np.max(pi[:6]) + np.min(pj[:6]))) / np.linalg.norm(oj)
        _, ij = solve(pi, np.zeros(3), qi, pj, oj, qj)
        ov, nrm, pt = ij["overlap"][0], ij["normal"][0].copy(), ij["point"][0].copy()
        _, ji = solve(pj, oj, qj, pi, np.zeros(3), qi)
        assert ji["overlap"][0] == pytest.approx(ov, rel=1e-8, abs=1e-12)
        np.testing.assert_allclose(ji["normal"][0], -nrm, atol=1e-8)
        np.testing.assert_allclose(ji["point"][0], pt, atol=1e-8)


def test_invariance_under_rigid_motion_and_length_unit():
    rng = np.random.default_rng(6)
    for _ in range(10):
        pi, pj, qi, qj = random_pair(rng, n_range=(2.0, 9.0))
        oj = rng.normal(size=3)
        oj *= 0.8 * (np.max(pi[:6]) + np.min(pj[:6])) / np.linalg.norm(oj)
        _, base = solve(pi, np.zeros(3), qi, pj, oj, qj)
        ov, nrm, pt = base["overlap"][0], base["normal"][0].copy(), base["point"][0].copy()
        # common rigid motion: rotate everything by g, translate by t
        g = ref.random_quaternion(rng)
        G = ref.rotation(g)
        t = rng.uniform(-5, 5, 3)
        from pardem.dynamics.rotation import quat_multiply
        gi, gj = np.zeros(4), np.zeros(4)
        quat_multiply(g, qi, gi)
        quat_multiply(g, qj, gj)
        _, moved = solve(pi, t, gi, pj, t + G @ oj, gj)
        assert moved["overlap"][0] == pytest.approx(ov, rel=1e-8, abs=1e-12)
        np.testing.assert_allclose(moved["normal"][0], G @ nrm, atol=1e-8)
        np.testing.assert_allclose(moved["point"][0], t + G @ pt, atol=1e-8)
        # change of unit: metres -> millimetres
        k = 1e-3
        scaled_i, scaled_j = pi.copy(), pj.copy()
        scaled_i[:6] *= k
        scaled_j[:6] *= k
        _, small = solve(scaled_i, np.zeros(3), qi, scaled_j, k * oj, qj)
        assert small["overlap"][0] == pytest.approx(k * ov, rel=1e-8, abs=1e-15)
        np.testing.assert_allclose(small["normal"][0], nrm, atol=1e-8)


def test_warm_start_converges_in_fewer_iterations_than_cold():
    rng = np.random.default_rng(7)
    P = 200
    pi = np.array([sq(*rng.uniform(0.5, 1.5, 3), *rng.uniform(2, 10, 2)) for _ in range(P)])
    pj = np.array([sq(*rng.uniform(0.5, 1.5, 3), *rng.uniform(2, 10, 2)) for _ in range(P)])
    qi = np.array([ref.random_quaternion(rng) for _ in range(P)])
    qj = np.array([ref.random_quaternion(rng) for _ in range(P)])
    direction = rng.normal(size=(P, 3))
    direction /= np.linalg.norm(direction, axis=1)[:, None]
    oj = direction * 0.8 * (np.min(pi[:, :6], axis=1) + np.min(pj[:, :6], axis=1))[:, None]
    batch = ElementPairBatch(pi, np.zeros((P, 3)), qi, pj, oj, qj)
    cold = batch.solve()["iterations"].copy()
    # small motion, as in one time step
    batch.move(origin_j=oj + 1e-4 * rng.normal(size=(P, 3)), quat_j=qj + 1e-4 * rng.normal(size=(P, 4)))
    out = batch.solve()
    warm = out["iterations"]
    assert np.all(out["status"] == narrow.STATUS_CONVERGED)
    assert np.median(warm) <= 3
    assert np.median(warm) < np.median(cold)
    assert np.mean(warm) < 0.5 * np.mean(cold)


def test_fallbacks_are_taken_and_reported():
    pi = sq(1.0, 0.7, 0.5, 6.0, 3.0)
    pj = sq(0.8, 0.6, 0.9, 4.5, 8.0)
    qi = axis_quat([1, 2, 3], 0.7)
    qj = axis_quat([-1, 0, 2], 1.1)
    oj = np.array([1.2, 0.4, 0.3])
    batch, out = solve(pi, np.zeros(3), qi, pj, oj, qj)
    assert out["status"][0] == narrow.STATUS_CONVERGED
    good = out["overlap"][0]
    assert good > 0
    # a broken warm start (NaN) fails at once; the cold retry converges and says so
    batch.arrays["warm_point"][:] = np.nan
    out = batch.solve()
    assert out["status"][0] == narrow.STATUS_RETRY_CONVERGED
    assert out["overlap"][0] == pytest.approx(good, rel=1e-9)
    # an iteration cap of one cannot converge: the last iterate (inside both) is used
    batch.forget()
    batch.max_iterations = 1
    batch.morph_steps = 0
    out = batch.solve()
    assert out["status"][0] in (narrow.STATUS_LAST_ITERATE, narrow.STATUS_SPHERE_FALLBACK)
    assert out["overlap"][0] > 0
    # zero iterations from a start outside both: the equal-volume-sphere contact
    batch.forget()
    batch.max_iterations = 0
    batch.move(origin_j=np.array([[1.75, 0.0, 0.0]]))
    out = batch.solve()
    assert out["status"][0] == narrow.STATUS_SPHERE_FALLBACK
    r = batch.arrays["elem_equal_radius"]
    assert out["overlap"][0] == pytest.approx(r[0] + r[1] - 1.75, rel=1e-12)


def test_separation_estimate_is_a_lower_bound_of_the_gap():
    """Apart: overlap = -(one own-gauge Newton step from X0 to each surface), a lower
    bound of the gap along n (convex gauges); its error table is in bench_narrow.py."""
    rng = np.random.default_rng(8)
    for _ in range(4):
        pi, pj, qi, qj = random_pair(rng, n_range=(2.0, 6.0))
        for depth in (-0.1, -0.01):
            oj, (ov_ref, *_rest) = reference_case(rng, pi, pj, qi, qj, depth)
            _, out = solve(pi, np.zeros(3), qi, pj, oj, qj)
            assert out["status"][0] == narrow.STATUS_CONVERGED
            assert ov_ref <= out["overlap"][0] < 0
            assert out["overlap"][0] == pytest.approx(ov_ref, rel=0.05)


def test_linear_solve_and_regularisation_path():
    rng = np.random.default_rng(9)
    M = rng.normal(size=(4, 4))
    b = rng.normal(size=4)
    system = np.concatenate([M, b[:, None]], axis=1)
    ratio = narrow.solve_augmented_4x4(system)
    assert ratio > 0
    np.testing.assert_allclose(system[:, 4], np.linalg.solve(M, b), rtol=1e-10)
    singular = np.zeros((4, 5))
    singular[:, :4] = np.outer(rng.normal(size=4), rng.normal(size=4))
    assert narrow.solve_augmented_4x4(singular) < narrow.SINGULAR_PIVOT


def _bordered_system(rng, curvature_floor):
    """Eq. 13's shape: [[A, b], [c^T, 0]] with A symmetric, and a right-hand side."""
    H = rng.normal(size=(3, 3))
    A = H @ H.T + curvature_floor * np.eye(3)
    g_i = rng.normal(size=3)
    g_j = -0.9 * g_i + 0.1 * rng.normal(size=3)
    system = np.zeros((4, 5))
    system[:3, :3] = A
    system[:3, 3] = 2.0 * g_j
    system[3, :3] = g_i - g_j
    system[:, 4] = rng.normal(size=4)
    return system


def test_bordered_solve_matches_elimination_and_bounds_its_pivots():
    """solve_bordered_4x4's closed form gives elimination's solution, also for a singular
    A (flat on flat: the augmented A' is regular), and never reports a system as better
    conditioned than elimination's smallest pivot says; a near-singular M goes to
    elimination itself, bit for bit."""
    rng = np.random.default_rng(21)
    for case in range(400):
        system = _bordered_system(rng, curvature_floor=10.0 ** rng.uniform(-14, 1))
        if case % 4 == 0:  # A singular, M still regular
            u, s, vt = np.linalg.svd(system[:3, :3])
            s[2] = 0.0
            system[:3, :3] = (u * s) @ u.T
        largest = np.abs(system[:, :4]).max()
        exact = np.linalg.solve(system[:, :4], system[:, 4])
        by_elimination = system.copy()
        pivot_ratio = narrow.solve_augmented_4x4(by_elimination)
        bordered = system.copy()
        ratio = narrow.solve_bordered_4x4(bordered, largest)
        assert narrow.SINGULAR_PIVOT < ratio <= pivot_ratio
        condition = np.linalg.cond(system[:, :4])
        np.testing.assert_allclose(bordered[:, 4], exact, rtol=0,
                                   atol=1e-14 * condition * np.abs(exact).max())
    for scale in (1e-7, 1e-12, 0.0):  # b -> 0: det M -> 0
        system = _bordered_system(rng, curvature_floor=1.0)
        system[:3, 3] *= scale
        by_elimination = system.copy()
        pivot_ratio = narrow.solve_augmented_4x4(by_elimination)
        bordered = system.copy()
        ratio = narrow.solve_bordered_4x4(bordered, np.abs(system[:, :4]).max())
        assert ratio == pivot_ratio and np.array_equal(bordered, by_elimination)
        if scale < 1e-10:
            assert ratio < narrow.SINGULAR_PIVOT


@pytest.mark.parametrize("n", [4.0, 3.5, 2.0])
def test_predicted_newton_exit_equals_fresh_evaluation(n):
    """A Newton exit on a predicted step (no confirming evaluation) returns Taylor-model
    values equal to a fresh evaluation at the returned point, which meets the tolerance."""
    rng = np.random.default_rng(int(10 * n))
    p_i, p_j = sq(1.0, 1.0, 1.5, n, n), sq(0.9, 0.9, 1.3, n, n)
    tolerance, scale = 1e-10, 0.8
    work, system, _ = narrow.make_workspace()
    predicted = 0
    for _ in range(30):
        R_ij = np.linalg.qr(rng.normal(size=(3, 3)))[0]
        R_ij *= np.sign(np.linalg.det(R_ij))
        direction = rng.normal(size=3)
        o_ij = 1.9 * direction / np.linalg.norm(direction)
        X = 0.5 * o_ij
        ok, _, lam, _, _ = narrow.midway_point_newton(p_i, p_j, o_ij, R_ij, n, scale, X, 1.0, 1e-13, 40, work, system)
        assert ok
        # restart from a point moved by 1e-7 of the size: one Newton step, then a predicted one
        X += 1e-7 * rng.normal(size=3)
        ok, its, lam, G_i, G_j = narrow.midway_point_newton(p_i, p_j, o_ij, R_ij, n, scale, X, lam, tolerance, 20, work, system)
        assert ok
        grad_i, grad_j = work[2].copy(), work[6].copy()
        fresh_i, fresh_j = np.zeros(3), np.zeros(3)
        F_i = narrow.own_value_grad_hess(p_i, X, n, fresh_i, np.zeros((3, 3)))
        F_j = narrow.framed_value_grad_hess(p_j, o_ij, R_ij, X, n, np.zeros(3), np.zeros((3, 3)), fresh_j, np.zeros((3, 3)))
        assert G_i == pytest.approx(F_i, abs=1e-13)
        assert G_j == pytest.approx(F_j, abs=1e-13)
        np.testing.assert_allclose(grad_i, fresh_i, rtol=0, atol=1e-11 * np.abs(fresh_i).max())
        np.testing.assert_allclose(grad_j, fresh_j, rtol=0, atol=1e-11 * np.abs(fresh_j).max())
        _, worst = narrow.residual_norm2(fresh_i, fresh_j, F_i, F_j, lam, scale)
        assert worst < tolerance
        predicted += its == 1 and np.abs(grad_i - fresh_i).max() > 0.0
    assert predicted > 0  # the predicted exit was exercised


@pytest.mark.parametrize("exponent", [1.0, 2.0, 2.5, 4.0, 7.0, 8.0])
def test_blockiness_root_equals_pow(exponent):
    """Square-root chains for 2, 4 and 8 (within an ulp of pow), pow otherwise."""
    hs = [0.0, 1e-300, 1e-5, 0.3, 1.0, 2.7, 1e40]
    hs += list(np.exp(np.random.default_rng(5).uniform(np.log(1e-12), np.log(1e3), 2000)))
    for h in hs:
        assert narrow.blockiness_root(h, exponent) == pytest.approx(h ** (1.0 / exponent), rel=4e-16)


FAILED_BEFORE = [  # (params_i, quat_i, params_j, origin_j, quat_j); origin_i = 0
    ([0.6758477188990322, 0.6758477188990322, 0.9792691629234064, 0.9792691629234064, 1.5109464368666587, 1.5109464368666587, 5.923436814374889, 7.572743785218004],
     [-0.7455091964445071, 0.5197875258250138, -0.12035367151745541, -0.3994395570867319],
     [2.396243403263131, 2.396243403263131, 6.866579479256718, 6.866579479256718, 1.7955401692261916, 1.7955401692261916, 7.553318718111091, 7.821675191337907],
     [-2.4000104467662076, -4.291688215334666, -0.18665662410731532],
     [-0.08854489313737923, 0.05689298262987916, -0.2512374485926021, 0.9621864345600835]),
    ([0.44452334224850903, 0.44452334224850903, 1.6004591706766311, 1.6004591706766311, 1.4055970261386632, 1.4055970261386632, 3.640518806586125, 7.34785049096971],
     [-0.7523247178138687, 0.20734517427882343, -0.3171134654000273, -0.5389383524407526],
     [7.0336971899861584, 7.0336971899861584, 6.920278154288386, 6.920278154288386, 1.9609601480850152, 1.9609601480850152, 5.3835093524572, 2.2603001524906023],
     [0.07795060067274082, -0.37798856108852974, -6.493021918453184],
     [-0.2598258494226705, -0.1955419451050814, -0.49632425802936536, 0.8049323614862985]),
    ([0.647150093263906, 0.647150093263906, 0.6360438719151568, 0.6360438719151568, 2.4294496859100074, 2.4294496859100074, 4.387995014711689, 2.8769088885220278],
     [0.2945941855640882, 0.20050063822859238, 0.9063895509583316, 0.22687384559554793],
     [1.1978077078364076, 1.1978077078364076, 3.905657642239094, 3.905657642239094, 4.867196119217761, 4.867196119217761, 7.881581130596842, 4.664327206889542],
     [0.7321915099674268, -0.6720772151605398, 3.9333899775458745],
     [-0.9352604026100135, -0.20327356472127175, 0.1933427859022328, -0.2158388388006795]),
    ([1.4815148905147366, 1.4815148905147366, 1.050771219664847, 1.050771219664847, 0.6423708279408151, 0.6423708279408151, 2.3662286049510985, 7.568772411129212],
     [0.42133765761052205, -0.790620262617311, -0.4195262256863453, 0.1462597845601531],
     [8.67309181873543, 8.67309181873543, 5.267022665432446, 5.267022665432446, 1.9523347870105507, 1.9523347870105507, 7.012682104944372, 3.9834641411676586],
     [2.402906022019411, 1.6395075169408118, -4.22527216430588],
     [-0.6526215609170717, -0.37965518632816414, -0.4026303682188647, 0.5175285734220221]),
    ([1.5762058570739264, 1.5762058570739264, 1.1023650161075411, 1.1023650161075411, 0.5755216170320842, 0.5755216170320842, 6.8281472687613345, 5.175535346916139],
     [0.6209054625155288, -0.02935530389479213, -0.5828060952507939, 0.5234039817293562],
     [5.3788948540671715, 5.3788948540671715, 1.3735447257454618, 1.3735447257454618, 4.4053717784755415, 4.4053717784755415, 5.557625100565439, 4.280503314621247],
     [-2.738189101475799, -4.499105969816527, -2.5569658999912543],
     [0.023577248063740057, 0.5497022019736966, -0.5697514041298027, -0.6104546993931069]),
]


@pytest.mark.parametrize("case", range(len(FAILED_BEFORE)))
def test_cold_pairs_the_default_schedule_misses_are_rescued_by_the_finer_retry(case):
    """The 5 of 31,571 random n <= 8 stress pairs whose cold solve failed with 2 morph
    shapes and 20 iterations (large size and aspect ratios, n1 != n2) converge on the
    second cold attempt, report it, and agree with the independent reference."""
    pi, qi, pj, oj, qj = (np.array(v) for v in FAILED_BEFORE[case])
    _, out = solve(pi, np.zeros(3), qi, pj, oj, qj)
    assert out["status"][0] == narrow.STATUS_RETRY_CONVERGED
    e_i = ref.Element(pi, np.zeros(3), qi / np.linalg.norm(qi))
    e_j = ref.Element(pj, oj, qj / np.linalg.norm(qj))
    ov_ref = ref.contact(e_i, e_j)[0]
    assert out["overlap"][0] == pytest.approx(ov_ref, rel=1e-6, abs=1e-12)


def test_spheres_apart_is_exact_next_to_touching():
    """spheres_apart (the sphere sweeps' early skip) never calls apart a pair that
    sphere_contact finds touching, however close to r_i + r_j the distance rounds, and
    it does skip pairs a relative 1e-9 beyond."""
    from pardem.contact.narrow import sphere_contact, spheres_apart
    rng = np.random.default_rng(17)
    normal, point = np.zeros(3), np.zeros(3)
    for _ in range(2000):
        r_i, r_j = rng.uniform(1e-4, 1e-2, 2)
        direction = rng.normal(size=3)
        direction /= np.linalg.norm(direction)
        c_i = rng.uniform(-0.05, 0.05, 3)
        for relative in (-1e-15, -4e-16, 0.0, 2e-16, 4e-16, 1e-15, 1e-9):
            c_j = c_i + (r_i + r_j) * (1.0 + relative) * direction
            overlap = sphere_contact(c_i, r_i, c_j, r_j, normal, point)
            if spheres_apart(c_i, r_i, c_j, r_j):
                assert overlap <= 0.0
            if relative >= 1e-9:
                assert spheres_apart(c_i, r_i, c_j, r_j)
