"""Leader-follower l-psi formation (dissertation chapter V) and the Procrustes distance over Helmert
coordinates (definitions 5.1-5.5)."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from wmr import formation as fm
from wmr import io_linearization as io
from wmr.model import RollingRobot, SlippingRobot
from wmr.params import DEFAULT
from wmr.scenarios import run_scenario

LOOK = 0.8
TRIANGLE = np.array([[0.0, 0.0], [-3.0, 3.5], [-3.5, -3.0]])


def _rot(a):
    return np.array([[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]])


def _brute_force_distance(X1, X2, scale):
    """Independent check: centre by subtracting the centroid, minimise over a fine angle grid."""
    A = X1 - X1.mean(axis=0)
    B = X2 - X2.mean(axis=0)
    if scale:
        A, B = A / np.linalg.norm(A), B / np.linalg.norm(B)
    angles = np.linspace(-math.pi, math.pi, 200001)
    c, s = np.cos(angles), np.sin(angles)
    # || A - B R(a) ||^2 for every angle
    bx, by = B[:, 0][:, None], B[:, 1][:, None]
    rx, ry = bx * c + by * s, -bx * s + by * c
    d2 = np.sum((A[:, 0][:, None] - rx) ** 2 + (A[:, 1][:, None] - ry) ** 2, axis=0)
    return math.sqrt(d2.min())


# ------------------------------------------------------------------ Helmert and Procrustes
def test_helmert_submatrix_is_the_printed_one_and_orthonormal():
    H = fm.helmert_submatrix(3)
    printed = np.array([[-1 / math.sqrt(2), 1 / math.sqrt(2), 0.0],
                        [-1 / math.sqrt(6), -1 / math.sqrt(6), 2 / math.sqrt(6)]])
    np.testing.assert_allclose(H, printed, atol=1e-15)
    for k in (2, 3, 5, 8):
        H = fm.helmert_submatrix(k)
        np.testing.assert_allclose(H @ H.T, np.eye(k - 1), atol=1e-14)
        np.testing.assert_allclose(H @ np.ones(k), 0.0, atol=1e-14)


@settings(max_examples=40, deadline=None)
@given(dx=st.floats(-50, 50), dy=st.floats(-50, 50), angle=st.floats(-math.pi, math.pi),
       scale=st.floats(0.05, 20.0))
def test_procrustes_is_zero_for_similar_configurations(dx, dy, angle, scale):
    X2 = scale * TRIANGLE @ _rot(angle).T + np.array([dx, dy])
    assert fm.procrustes_distance(TRIANGLE, X2) == pytest.approx(0.0, abs=1e-6)
    # size-and-shape: zero for rigid motions only; a scaling by s leaves |1 - s| ||H X||
    rigid = TRIANGLE @ _rot(angle).T + np.array([dx, dy])
    assert fm.procrustes_distance(TRIANGLE, rigid, scale=False) == pytest.approx(0.0, abs=1e-6)
    nrm = np.linalg.norm(fm.helmert_coordinates(TRIANGLE))
    assert fm.procrustes_distance(TRIANGLE, scale * TRIANGLE, scale=False) == \
        pytest.approx(abs(1 - scale) * nrm, rel=1e-9, abs=1e-9)


@pytest.mark.parametrize("other", [
    np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]]),                 # collinear
    np.array([[0.0, 0.0], [1.0, 0.0], [0.5, math.sqrt(3) / 2]]),    # equilateral
    TRIANGLE * np.array([1.0, -1.0]),                                # mirror image
    np.array([[0.3, -1.0], [2.0, 5.0], [-4.0, 0.2]]),
])
def test_procrustes_is_positive_otherwise_and_matches_brute_force(other):
    for scale in (True, False):
        d = fm.procrustes_distance(TRIANGLE, other, scale=scale)
        assert d > 1e-3
        assert d == pytest.approx(_brute_force_distance(TRIANGLE, other, scale), rel=1e-6)
    assert fm.procrustes_distance(TRIANGLE, other) <= math.sqrt(2) + 1e-12


def test_procrustes_bad_input():
    with pytest.raises(ValueError, match="same shape"):
        fm.procrustes_distance(TRIANGLE, TRIANGLE[:2])
    with pytest.raises(ValueError, match="two distinct landmarks"):
        fm.procrustes_distance(TRIANGLE, np.zeros((3, 2)))
    with pytest.raises(ValueError, match="k must be an integer >= 2"):
        fm.helmert_submatrix(1)
    with pytest.raises(ValueError, match="k x m matrix"):
        fm.procrustes_distance(np.zeros(3), np.zeros(3))


# ------------------------------------------------------------------ l-psi geometry and control
def test_angle_convention_places_the_seed_followers_behind_left_and_right():
    """psi = pi/4 and 3pi/4 point from the leader towards its seed starts [-4, 4] and [-4, -4]."""
    for spec, start in zip((fm.FollowerSpec(5.0, math.pi / 4), fm.FollowerSpec(5.0, 3 * math.pi / 4)),
                           ((-4.0, 4.0), (-4.0, -4.0))):
        off = spec.offset_in_leader_frame()
        assert np.linalg.norm(off) == pytest.approx(5.0)
        np.testing.assert_allclose(off / 5.0, np.array(start) / math.hypot(*start), atol=1e-12)
    rob = RollingRobot()
    xl = rob.initial_state((0.0, 0.0, 0.0))
    xf = rob.initial_state((-4.0 - LOOK, 4.0, 0.0))    # look-ahead point at leader Pc + (-4, 4)
    l, psi = fm.l_psi(xf, xl, LOOK, DEFAULT)
    assert l == pytest.approx(4 * math.sqrt(2)) and psi == pytest.approx(math.pi / 4)


def test_gains_5_2_reproduce_the_seed_numbers():
    g = fm.AwareFormationGains.matching(fm.BlindFormationGains(), 100.0)
    assert (g.kpd, g.kvd, g.kid) == (50.0, 200.5, 102.0)
    assert (g.kpa, g.kva, g.kia) == (50.0, 200.5, 102.0)
    assert fm.AwareFormationGains() == g


def _rand(rng, slip):
    x = np.array([rng.uniform(-5, 5), rng.uniform(-5, 5), rng.uniform(-3, 3), rng.uniform(0.5, 3),
                  rng.uniform(-0.02, 0.02) if slip else 0.0, rng.uniform(-1, 1), 0.0, 0.0])
    f = (1.002, 0.999) if slip else (1.0, 1.0)
    x[6] = (x[3] + DEFAULT.b * x[5]) / DEFAULT.r * f[0]
    x[7] = (x[3] - DEFAULT.b * x[5]) / DEFAULT.r * f[1]
    return x


def _world(c, s, v):
    return np.array([v[0] * c - v[1] * s, v[0] * s + v[1] * c])


def test_slip_aware_follower_linearises_l_and_psi_exactly():
    """Along the joint motion (leader with its torques, follower with the controller's), l''' and
    psi''' equal targets of the form (5.2)."""
    rng = np.random.default_rng(5)
    P = DEFAULT.replace(torque_limit_Nm=1e9)
    rob = SlippingRobot(P, friction=2.0)          # high friction: the traction guard stays off
    mp = io.model_vector(rob)

    def outs(xf, xl):
        tf, tl = io.slip_terms(xf, mp, LOOK), io.slip_terms(xl, mp, 0.0)
        c, s, cl, sl = math.cos(xf[2]), math.sin(xf[2]), math.cos(xl[2]), math.sin(xl[2])
        rho = DEFAULT.d + LOOK
        z = complex(xf[0] + rho * c - xl[0] - DEFAULT.d * cl, xf[1] + rho * s - xl[1] - DEFAULT.d * sl)
        z1 = complex(*(_world(c, s, (xf[3], tf[4] + LOOK * xf[5])) - _world(cl, sl, (xl[3], tl[4]))))
        z2 = complex(*(_world(c, s, (tf[13], tf[14])) - _world(cl, sl, (tl[13], tl[14]))))
        w1, w2 = z1 / z, z2 / z - (z1 / z) ** 2
        return np.array([abs(z), abs(z) * w1.real, abs(z) * (w2.real + w1.real ** 2),
                         math.atan2(z.imag, z.real) - xl[2], w1.imag - xl[5], w2.imag - tl[2]])
    g = np.array([2.0, 6.0, 4.0, 3.0, 7.0, 5.0])   # any gains: exactness is what is tested
    for _ in range(4):
        xf, xl = _rand(rng, True), _rand(rng, True)
        ang = rng.uniform(-math.pi, math.pi)              # follower about 5 m from the leader,
        xf[:2] = xl[:2] + 5.0 * np.array([math.cos(ang), math.sin(ang)])
        xf[2:4] = xl[2] + rng.uniform(-0.3, 0.3), xl[3] + rng.uniform(-0.3, 0.3)   # moving alike
        xf[5] = xl[5] + rng.uniform(-0.3, 0.3)
        xf[6] = (xf[3] + DEFAULT.b * xf[5]) / DEFAULT.r * 1.002
        xf[7] = (xf[3] - DEFAULT.b * xf[5]) / DEFAULT.r * 0.999
        F = rob.outputs(xl, (0.0, 0.0))                   # leader torques near r F_i (a sane
        tl1, tl2 = DEFAULT.r * np.array([F["F1"], F["F2"]]) + rng.uniform(-0.01, 0.01, 2)  # one)
        t1, t2, _, _ = fm._follower_aware(xf, xl, mp, mp, LOOK, 5.0, 0.5, tl1, tl2, g)
        assert max(abs(t1), abs(t2)) < 0.95 * DEFAULT.r * 2.0 * 88.0
        e = 1e-6
        ff, fl = rob.rhs(xf, (t1, t2)), rob.rhs(xl, (tl1, tl2))
        d = (outs(xf + e * ff, xl + e * fl) - outs(xf - e * ff, xl - e * fl)) / (2 * e)
        o = outs(xf, xl)
        epsi = (o[3] - 0.5 * math.pi - 0.5 + math.pi) % (2 * math.pi) - math.pi
        assert d[0] == pytest.approx(o[1], abs=1e-6) and d[3] == pytest.approx(o[4], abs=1e-6)
        assert d[2] == pytest.approx(-4 * o[2] - 6 * o[1] - 2 * (o[0] - 5), rel=1e-5, abs=1e-4)
        assert d[5] == pytest.approx(-5 * o[5] - 7 * o[4] - 3 * epsi, rel=1e-5, abs=1e-4)


def test_slip_blind_follower_linearises_the_rolling_robot():
    rng = np.random.default_rng(6)
    rob = RollingRobot(DEFAULT.replace(torque_limit_Nm=1e9))
    mp = io.model_vector(rob)

    def outs(xf, xl):
        c, s, cl, sl = math.cos(xf[2]), math.sin(xf[2]), math.cos(xl[2]), math.sin(xl[2])
        rho = DEFAULT.d + LOOK
        z = complex(xf[0] + rho * c - xl[0] - DEFAULT.d * cl, xf[1] + rho * s - xl[1] - DEFAULT.d * sl)
        z1 = complex(*(_world(c, s, (xf[3], rho * xf[5])) - _world(cl, sl, (xl[3], DEFAULT.d * xl[5]))))
        w1 = z1 / z
        return np.array([abs(z), abs(z) * w1.real, math.atan2(z.imag, z.real) - xl[2], w1.imag - xl[5]])
    g = np.array([0.5, 2.0, 0.5, 2.0])
    for _ in range(4):
        xf, xl = _rand(rng, False), _rand(rng, False)
        tl1, tl2 = rng.uniform(-2, 2, 2)
        t1, t2, _, _ = fm._follower_blind(xf, xl, mp, LOOK, 5.0, 0.5, tl1, tl2, g)
        e = 1e-6
        ff, fl = rob.rhs(xf, (t1, t2)), rob.rhs(xl, (tl1, tl2))
        d = (outs(xf + e * ff, xl + e * fl) - outs(xf - e * ff, xl - e * fl)) / (2 * e)
        o = outs(xf, xl)
        epsi = (o[2] - 0.5 * math.pi - 0.5 + math.pi) % (2 * math.pi) - math.pi
        assert d[1] == pytest.approx(-2 * o[1] - 0.5 * (o[0] - 5), rel=1e-6, abs=1e-6)
        assert d[3] == pytest.approx(-2 * o[3] - 0.5 * epsi, rel=1e-6, abs=1e-6)


def test_bad_follower_arguments():
    rob = SlippingRobot()
    with pytest.raises(ValueError, match="distance_m must be > 0"):
        fm.FollowerSpec(0.0, 0.5)
    with pytest.raises(TypeError, match="spec must be a FollowerSpec"):
        fm.LPsiFollower(rob, (5.0, 0.5))
    with pytest.raises(TypeError, match="must be BlindFormationGains"):
        fm.LPsiFollower(rob, fm.FollowerSpec(5, 0.5), design="slip_blind",
                        gains=fm.AwareFormationGains())
    with pytest.raises(ValueError, match="not Hurwitz"):
        fm.AwareFormationGains(kpd=30000.0)
    with pytest.raises(ValueError, match="needs a SlippingRobot"):
        fm.LPsiFollower(RollingRobot(), fm.FollowerSpec(5, 0.5), design="slip_aware")


# ------------------------------------------------------------------ seed scenarios (chapter V)
@pytest.fixture(scope="module")
def formations():
    return {k: run_scenario(f"formation_case{k}") for k in (1, 2, 3)}


def test_formation_case1_keeps_the_triangle(formations):
    """Seed Fig. 5.2: the triangle is preserved along the L. Thresholds: shape distance never
    above 0.15 (the start, whose shape differs from the desired one by 0.09, is the worst) and
    below 0.02 at the end; followers end within 5 cm and 0.05 rad of their places."""
    s = formations[1]["leader"].info["summary"]
    assert s["peak_shape_distance"] < 0.15
    assert s["final_shape_distance"] < 0.02
    for k in (1, 2):
        assert s[f"follower{k}_final_distance_error_m"] < 0.05
        assert s[f"follower{k}_final_angle_error_rad"] < 0.05


def test_formation_case2_breaks_the_triangle(formations):
    """Seed Fig. 5.4: with slip and slip-blind controllers the formation is broken. Thresholds:
    shape distance above 0.4 at its peak and above 0.3 at the end; the size-and-shape distance
    exceeds 10 m (a follower is lost)."""
    s = formations[2]["leader"].info["summary"]
    assert s["peak_shape_distance"] > 0.4
    assert s["final_shape_distance"] > 0.3
    assert s["peak_size_shape_distance_m"] > 10.0


def test_formation_case3_restores_the_triangle(formations):
    """Seed Fig. 5.6: slip-aware controllers restore the formation. Thresholds: shape distance
    below 0.05 at the end (and below case II's peak throughout); followers end within 0.2 m and
    0.05 rad of their places."""
    s2 = formations[2]["leader"].info["summary"]
    s = formations[3]["leader"].info["summary"]
    assert s["final_shape_distance"] < 0.05
    assert s["peak_shape_distance"] < s2["peak_shape_distance"]
    for k in (1, 2):
        assert s[f"follower{k}_final_distance_error_m"] < 0.2
        assert s[f"follower{k}_final_angle_error_rad"] < 0.05
    d = formations[3]["leader"].controller["shape_distance"]
    assert np.all(np.isfinite(d)) and d[-1] < 0.2 * d.max()
