"""Tests of shoal.reference, the NumPy transcription of docs/model.md.

These tests check three things:
* every test vector in docs/model.md §5, plus the derived values of §4, the §7.18 arrival times and
  the §8 local minima;
* that every conservative field equals minus the finite-difference gradient of its potential;
* the invariants of the formation term and the exact behaviour of the integrator.

The module is loaded from its file, so these tests run without building the Rust core. Warnings
are errors (pyproject.toml), and nothing here warns.
"""

from __future__ import annotations

import importlib.util
import math
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from scipy import optimize

_REF_PATH = Path(__file__).resolve().parents[1] / "python" / "shoal" / "reference.py"
_spec = importlib.util.spec_from_file_location("shoal_reference_under_test", _REF_PATH)
ref = importlib.util.module_from_spec(_spec)
sys.modules[_spec.name] = ref
_spec.loader.exec_module(ref)

EPS, D, R, H, A, B = 0.1, 7.0, 8.4, 0.2, 5.0, 5.0
R_ALPHA = ref.sigma_norm_scalar(R, EPS)
D_ALPHA = ref.sigma_norm_scalar(D, EPS)
TOL = 1e-6            # tables printed with 6 decimals

FAST = settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
SLOWER = settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def formation_term(c1=1.0, c2=1.0, **kw):
    term = {"type": "formation", "c1_alpha": c1, "c2_alpha": c2, "epsilon": EPS, "d": D, "r": R,
            "h": H, "a": A, "b": B}
    term.update(kw)
    return term


def r1_term(kind):
    """Return the first R1 term of the given type."""
    return next(t for t in ref.r1_spec()["terms"] if t["type"] == kind)


def literal_attraction():
    """Return the literal-paper attraction of §4: lambda = 1, L_g = 1 m, no conic, printed sign."""
    return {"type": "exponential_attraction", "lambda": 1.0, "alpha_g": 5.0, "beta": 0.5, "m": 2.0,
            "l_g": 1.0, "conic": False, "printed_sign": True}


def literal_repulsion():
    return {"type": "exponential_repulsion", "lambda": 1.0, "alpha_o": 1.0, "gamma": 2.0, "n": 2.0,
            "l_o": 1.0}


def sep(s):
    """Return the sigma-norm of a Euclidean separation s (m)."""
    return ref.sigma_norm_scalar(s, EPS)


# ---------------------------------------------------------------------------
# §5 test vectors
# ---------------------------------------------------------------------------

def test_sigma_norm_table():
    assert ref.sigma_norm(np.array([3.0, 4.0]), EPS) == pytest.approx(8.708287, abs=TOL)
    np.testing.assert_allclose(ref.sigma_grad(np.array([3.0, 4.0]), EPS), [1.603567, 2.138090], atol=TOL)
    assert ref.sigma_norm(np.array([1.0, 0.0]), EPS) == pytest.approx(0.488088, abs=TOL)
    assert D_ALPHA == pytest.approx(14.289916, abs=TOL)
    assert R_ALPHA == pytest.approx(18.383094, abs=TOL)
    assert ref.sigma_norm_scalar(4.2, EPS) == pytest.approx(6.625282, abs=TOL)
    assert ref.sigma_norm_scalar(5.04, EPS) == pytest.approx(8.815313, abs=TOL)


def test_sigma_norm_vectorises_and_matches_scalar_form():
    z = np.array([[[3.0, 4.0], [1.0, 0.0]], [[0.0, 0.0], [-7.0, 0.0]]])
    out = ref.sigma_norm(z, EPS)
    assert out.shape == (2, 2)
    np.testing.assert_allclose(out, ref.sigma_norm_scalar(np.linalg.norm(z, axis=-1), EPS), rtol=1e-14)
    assert ref.sigma_grad(z, EPS).shape == z.shape
    np.testing.assert_allclose(ref.sigma1_vec(np.array([3.0, 4.0])), np.array([3.0, 4.0]) / math.sqrt(26))
    assert ref.sigma1(1.0) == pytest.approx(1 / math.sqrt(2))


@pytest.mark.parametrize(("z", "h02", "h09"), [
    (0.1, 1.0, 1.0), (0.5, 0.691342, 1.0), (0.6, 0.5, 1.0), (0.9, 0.038060, 1.0),
    (0.95, 0.009607, 0.5), (1.0, 0.0, 0.0), (1.5, 0.0, 0.0),
])
def test_bump_table(z, h02, h09):
    assert ref.bump(z, 0.2) == pytest.approx(h02, abs=TOL)
    assert ref.bump(z, 0.9) == pytest.approx(h09, abs=TOL)


def test_bump_is_c1_and_bounded():
    z = np.linspace(-0.5, 1.5, 4001)
    delta = 1e-7
    for h in (0.0, 0.2, 0.9):
        rho = ref.bump(z, h)
        assert np.all((rho >= 0) & (rho <= 1))
        for knot in (h, 1.0) if h > 0 else (1.0,):  # one-sided slopes agree (both 0) at the knots
            right = (ref.bump(knot + delta, h) - ref.bump(knot, h)) / delta
            left = (ref.bump(knot, h) - ref.bump(knot - delta, h)) / delta
            assert abs(right - left) < 1e-4 and abs(right) < 1e-4


def test_phi_table():
    assert ref.phi(0.0, 5, 5) == pytest.approx(0.0, abs=TOL)
    assert ref.phi(1.0, 5, 5) == pytest.approx(3.535534, abs=TOL)
    assert abs(1 - 5) / math.sqrt(4 * 1 * 5) == pytest.approx(0.894427, abs=TOL)
    assert ref.phi(0.0, 1, 5) == pytest.approx(0.0, abs=TOL)
    assert ref.phi(1e12, 1, 5) == pytest.approx(1.0, abs=TOL)
    assert ref.phi(-1e12, 1, 5) == pytest.approx(-5.0, abs=TOL)
    s = np.linspace(-1e3, 1e3, 1001)
    values = ref.phi(s, 1, 5)
    assert np.all((values > -5) & (values < 1))


@pytest.mark.parametrize(("s", "z", "phi_a", "a_ij", "n_norm"), [
    (3.0, 3.784049, -4.976847, 0.999868, 2.176429),
    (5.0, 8.708287, -3.631804, 0.737926, 2.672612),
    (6.0, 11.447611, -2.148122, 0.455439, 2.797514),
    (7.0, 14.289916, 0.0, 0.179265, 2.881854),
    (7.5, 15.739075, 0.319577, 0.077656, 2.913858),
    (8.0, 17.202941, 0.074744, 0.015805, 2.940858),
    (8.4, 18.383094, 0.0, 0.0, 2.959508),
])
def test_phi_alpha_table(s, z, phi_a, a_ij, n_norm):
    zs = sep(s)
    assert zs == pytest.approx(z, abs=TOL)
    assert ref.phi_alpha(zs, R_ALPHA, D_ALPHA, H, A, B) == pytest.approx(phi_a, abs=TOL)
    assert ref.bump(zs / R_ALPHA, H) == pytest.approx(a_ij, abs=TOL)
    assert np.linalg.norm(ref.sigma_grad(np.array([s, 0.0]), EPS)) == pytest.approx(n_norm, abs=TOL)


def test_psi_alpha_values_and_properties():
    values = ref.psi_alpha(sep(np.array([3.0, 5.0, 8.4])), R_ALPHA, D_ALPHA, H, A, B)
    np.testing.assert_allclose(values, [33.526282, 11.372870, 0.735901], atol=TOL)
    assert ref.psi_alpha(D_ALPHA, R_ALPHA, D_ALPHA, H, A, B) == 0.0
    z = np.linspace(0.0, 25.0, 101)
    psi = ref.psi_alpha(z, R_ALPHA, D_ALPHA, H, A, B)
    assert np.all(psi >= 0)
    beyond = psi[z >= R_ALPHA]
    np.testing.assert_allclose(beyond, beyond[0], rtol=0, atol=1e-12)


@given(z=st.floats(0.0, 24.0))
@FAST
def test_psi_alpha_derivative_is_phi_alpha(z):
    step = 1e-5
    fd = (ref.psi_alpha(z + step, R_ALPHA, D_ALPHA, H, A, B)
          - ref.psi_alpha(z - step, R_ALPHA, D_ALPHA, H, A, B)) / (2 * step)
    assert fd == pytest.approx(ref.phi_alpha(z, R_ALPHA, D_ALPHA, H, A, B), abs=1e-7)


@pytest.mark.parametrize(("s", "phi_b", "b_k"), [
    (1.0, -1.986984, 1.0), (3.0, -1.943280, 1.0), (4.0, -1.245049, 0.859982), (4.2, 0.0, 0.0),
])
def test_phi_beta_table(s, phi_b, b_k):
    d_beta = ref.sigma_norm_scalar(4.2, EPS)
    assert ref.phi_beta(sep(s), d_beta, 0.9) == pytest.approx(phi_b, abs=TOL)
    assert ref.bump(sep(s) / d_beta, 0.9) == pytest.approx(b_k, abs=TOL)


def test_three_agent_alpha():
    q = np.array([[0.0, 0.0], [6.0, 0.0], [0.0, 8.0]])
    p = np.array([[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0]])
    u = ref.formation(q, p, formation_term(1.0, 1.0))
    np.testing.assert_allclose(u, [[-6.496453, 0.675251], [6.464843, -0.455439], [0.031610, -0.219812]],
                               atol=TOL)
    np.testing.assert_allclose(u.sum(axis=0), 0.0, atol=1e-12)


@pytest.mark.parametrize(("rho", "f", "u_att"), [
    (1.0, 0.011111, None), (10.0, 0.110864, 0.554939), (75.0, 0.735414, None),
    (150.0, 1.010884, 98.367335), (150.5, 1.010884, None), (1000.0, 1.010884, None),
    (300.0, 1.010884, 250.0),
])
def test_r1_attraction_table(rho, f, u_att):
    term = r1_term("exponential_attraction")
    assert ref.attraction_magnitude(rho, term) == pytest.approx(f, abs=TOL)
    if u_att is not None:
        assert ref.attraction_potential(rho, term) == pytest.approx(u_att, abs=TOL)


@pytest.mark.parametrize(("rho", "f", "u_rep"), [
    (0.0, 0.0, 50.0), (5.0, 6.065307, 30.326533), (7.5, 4.869787, None),
    (10.0, 2.706706, 6.766764), (15.0, 0.333270, None), (20.0, 0.013419, None),
])
def test_r1_repulsion_table(rho, f, u_rep):
    term = r1_term("exponential_repulsion")
    assert ref.repulsion_length(5.0, term) == pytest.approx(10.0)
    assert ref.repulsion_magnitude(rho, 5.0, term) == pytest.approx(f, abs=TOL)
    if u_rep is not None:
        assert ref.repulsion_potential(rho, 5.0, term) == pytest.approx(u_rep, abs=TOL)


def test_classic_repulsions_table():
    q = np.array([[3.0, 4.0]])
    obstacles = [{"type": "disc", "centre": [0.0, 0.0], "radius": 1.0}]
    goal = [10.0, 10.0]
    k = ref.khatib_repulsion(q, obstacles, {"type": "khatib_repulsion", "eta": 1.0, "rho0": 10.0})
    s = ref.paper_literal_repulsion(q, obstacles, goal, {"type": "paper_literal_repulsion", "eta": 1.0})
    g = ref.ge_cui_repulsion(q, obstacles, goal,
                             {"type": "ge_cui_repulsion", "eta": 1.0, "rho0": 10.0, "kappa": 2.0})
    # Compare at the precision printed in docs/model.md (half a unit of the last digit).
    np.testing.assert_allclose(k[0], [0.0024, 0.0032], rtol=0, atol=5e-5)
    np.testing.assert_allclose(s[0], [0.003014, 0.003630], rtol=0, atol=5e-7)
    np.testing.assert_allclose(g[0], [0.274, 0.332], rtol=0, atol=5e-4)


def test_r1_derived_values():
    att = r1_term("exponential_attraction")
    rep = r1_term("exponential_repulsion")
    c2 = r1_term("damping")["c2_gamma"]
    rho_star, f_star = ref.attraction_peak(att)
    assert rho_star == pytest.approx(150.0, abs=1e-9)
    assert f_star == pytest.approx(1.010884, abs=TOL)
    assert ref.critical_damping(att) == pytest.approx(0.210819, abs=TOL)
    assert c2 == pytest.approx(0.210819, abs=TOL)
    # The repulsion peaks on the surface (R = 5 m), with the force and barrier printed in §4.
    rho = np.linspace(0.0, 40.0, 40001)
    f = ref.repulsion_magnitude(rho, 5.0, rep)
    assert rho[np.argmax(f)] == pytest.approx(5.0, abs=1e-3)
    assert ref.repulsion_magnitude(5.0, 5.0, rep) == pytest.approx(6.065307, abs=TOL)
    assert ref.repulsion_potential(5.0, 5.0, rep) == pytest.approx(30.33, abs=5e-3)
    assert np.all(np.diff(f[rho >= 5.0]) < 0)          # "closer => larger" in free space
    # The far-field terminal speed is f*/c2_gamma = e^-1/2 sqrt(lambda alpha_g)/2, independent of L_g.
    assert f_star / c2 == pytest.approx(4.80, abs=5e-3)
    for l_g in (10.0, 150.0, 1000.0):
        term = dict(att, l_g=l_g)
        speed = ref.attraction_peak(term)[1] / ref.critical_damping(term)
        assert speed == pytest.approx(math.exp(-0.5) * math.sqrt(50.0 * 5.0) / 2, rel=1e-12)


def test_attraction_is_c1_and_convex_with_conic():
    term = r1_term("exponential_attraction")
    rho = np.linspace(0.0, 600.0, 60001)
    u = ref.attraction_potential(rho, term)
    f = ref.attraction_magnitude(rho, term)
    np.testing.assert_allclose(np.gradient(u, rho)[1:-1], f[1:-1], atol=1e-4)
    assert np.all(np.diff(f) >= -1e-15)                 # f non-decreasing: U radially convex
    assert u[0] == 0.0 and np.all(u[1:] > 0)


def test_literal_exponential_coefficients_vanish():
    att = literal_attraction()
    assert ref.attraction_magnitude(1.0, att) == pytest.approx(3.03265, abs=5e-6)
    assert ref.attraction_magnitude(5.0, att) == pytest.approx(9.3e-5, abs=0.05e-5)
    assert ref.attraction_magnitude(10.0, att) == pytest.approx(9.6e-21, abs=0.05e-21)
    assert math.exp(-0.5 * 100.0 ** 2) == 0.0
    assert ref.attraction_magnitude(100.0, att) == 0.0
    # The printed sign has its maximum at the goal, so the force points away from it.
    goal = [0.0, 0.0]
    force = ref.exponential_attraction(np.array([[1.0, 0.0]]), goal, att)
    np.testing.assert_allclose(force, [[3.03265, 0.0]], atol=5e-6)
    assert ref.attraction_potential(0.0, att) == pytest.approx(5.0)

    rep = literal_repulsion()
    rho = np.linspace(0.0, 3.0, 30001)
    f = ref.repulsion_magnitude(rho, 1.0, rep)
    assert rho[np.argmax(f)] == pytest.approx(0.5, abs=1e-4)
    assert f.max() == pytest.approx(1.21306, abs=5e-6)
    assert ref.repulsion_magnitude(2.0, 1.0, rep) == pytest.approx(2.7e-3, abs=0.05e-3)
    assert ref.repulsion_magnitude(0.0, 1.0, rep) == 0.0


def test_zero_distance_values_are_defined():
    goal = [1.0, 2.0]
    q = np.array([goal, [4.0, 6.0]])
    for term in (r1_term("exponential_attraction"), literal_attraction(),
                 {"type": "classic_attraction", "xi": 5.0, "m": 2.0}):
        exponential = term["type"] == "exponential_attraction"
        fn = ref.exponential_attraction if exponential else ref.classic_attraction
        force = fn(q, goal, term)
        assert np.all(np.isfinite(force)) and np.all(force[0] == 0.0)
    obstacles = [{"type": "disc", "centre": goal, "radius": 5.0}]
    force = ref.exponential_repulsion(q, obstacles, r1_term("exponential_repulsion"))
    assert np.all(force[0] == 0.0) and np.all(np.isfinite(force))
    assert ref.exponential_repulsion_potential(q, obstacles, r1_term("exponential_repulsion"))[0] == 50.0
    fv = ref.velocity_repulsion(q, np.ones_like(q), obstacles, r1_term("velocity_repulsion"))
    assert np.all(fv[0] == 0.0)


def test_classic_attraction_is_unusable_in_si():
    f = ref.classic_attraction(np.array([[400.0, 0.0]]), [0.0, 0.0], {"xi": 5.0, "m": 2.0})
    np.testing.assert_allclose(f, [[-4000.0, 0.0]])


# ---------------------------------------------------------------------------
# §4 scenario, §7.18 arrival times, §8 local minima
# ---------------------------------------------------------------------------

def test_paper_initial_state_and_variants():
    q0, p0 = ref.paper_initial_state()
    assert q0.shape == p0.shape == (10, 2)
    np.testing.assert_array_equal(q0[0], [10.0, 10.0])
    np.testing.assert_array_equal(q0[4], [38.0, 10.0])
    np.testing.assert_array_equal(q0[5], [10.0, 17.0])
    np.testing.assert_array_equal(q0[9], [38.0, 17.0])
    speed = np.linalg.norm(p0, axis=1)
    assert speed.min() == pytest.approx(1.05, abs=5e-3)
    assert speed.max() == pytest.approx(18.87, abs=5e-3)
    assert speed.mean() == pytest.approx(12.7, abs=0.05)
    pb = ref.decelerate_b(p0)
    np.testing.assert_allclose(np.linalg.norm(pb, axis=1), speed - 0.8, rtol=1e-12)
    assert np.linalg.norm(pb[5]) == pytest.approx(0.253, abs=5e-4)
    np.testing.assert_allclose(pb[:, 0] * p0[:, 1] - pb[:, 1] * p0[:, 0], 0.0, atol=1e-12)   # direction kept
    np.testing.assert_array_equal(ref.decelerate_b(np.array([[0.3, 0.4], [0.0, 0.0]])), 0.0)
    np.testing.assert_allclose(ref.decelerate_c(p0), 0.8 * p0)


def _arrival_times(spec, p0):
    q0, _ = ref.paper_initial_state()
    out = ref.simulate(q0, p0, spec, steps=round(ref.R1_DURATION / spec["dt"]), record_every=5)
    goal = np.asarray(spec["target"]["position"])
    inside = np.linalg.norm(out["q"] - goal, axis=-1) <= spec["target"]["safe_radius"]
    assert inside.any(axis=0).all(), "every AUV reaches the safe area"
    centres = np.array([ob["centre"] for ob in spec["obstacles"]])
    clearance = np.linalg.norm(out["q"][:, :, None, :] - centres, axis=-1) - 5.0
    return out["t"][np.argmax(inside, axis=0)], clearance.min()


def test_r1_run_reaches_goal_and_avoids_obstacles():
    """Check the paper's claim under R1 (§4).

    The last arrival is at 118.9 s with the conic field and at 198.9 s without it (§7.18).
    """
    spec = ref.r1_spec()
    _, p0 = ref.paper_initial_state()
    arrivals, clearance = _arrival_times(spec, p0)
    assert clearance > 0.0
    assert arrivals.max() == pytest.approx(118.9, abs=0.1)
    no_conic = ref.r1_spec()
    next(t for t in no_conic["terms"] if t["type"] == "exponential_attraction")["conic"] = False
    arrivals, clearance = _arrival_times(no_conic, p0)
    assert clearance > 0.0
    assert arrivals.max() == pytest.approx(198.9, abs=0.1)


def test_local_minima_behind_the_wall():
    """§8: with the goal at (100, 300), R1 has minima at (90.139, 91.185) and (109.861, 91.185)."""
    spec = ref.r1_spec()
    spec["target"]["position"] = [100.0, 300.0]

    def force(x):
        q = np.asarray(x, dtype=float)[None, :]
        return ref.control(q, np.zeros_like(q), spec)[0]

    def stiffness(x, step=1e-5):
        return -np.column_stack([(force(x + e) - force(x - e)) / (2 * step) for e in np.eye(2) * step])

    for guess, expected in (([90.0, 91.0], [90.139, 91.185]), ([110.0, 91.0], [109.861, 91.185])):
        x = optimize.fsolve(force, guess, xtol=1e-12)
        np.testing.assert_allclose(x, expected, atol=5e-4)
        eig = np.sort(np.linalg.eigvals(stiffness(x)).real)
        np.testing.assert_allclose(eig, [0.239, 0.350], atol=5e-4)
    saddle = optimize.fsolve(force, [100.0, 87.0], xtol=1e-12)
    np.testing.assert_allclose(saddle, [100.0, 87.3], atol=0.05)
    out = ref.simulate(np.array([[97.0, 0.0]]), np.zeros((1, 2)), spec, steps=15000, record_every=15000)
    np.testing.assert_allclose(out["q"][-1, 0], [90.14, 91.18], atol=5e-3)


# ---------------------------------------------------------------------------
# Conservative fields: force = -grad U (central differences)
# ---------------------------------------------------------------------------

def fd_grad_per_agent(potential, q, step):
    """Return the central-difference gradient of a per-agent potential potential(q) -> (N,). Shape (N, D)."""
    grad = np.zeros_like(q)
    for d in range(q.shape[1]):
        e = np.zeros_like(q)
        e[:, d] = step
        grad[:, d] = (potential(q + e) - potential(q - e)) / (2 * step)
    return grad


def assert_conservative(force, potential, q, step, scale):
    """Check force(q) = -grad potential(q) to a relative 1e-6.

    The absolute floor is 1e-8 * scale (a typical force) plus the round-off of the difference
    quotient, 100 eps |U| / step.
    """
    f = force(q)
    g = fd_grad_per_agent(potential, q, step)
    roundoff = 100 * np.finfo(float).eps * np.max(np.abs(potential(q))) / step
    np.testing.assert_allclose(f, -g, rtol=1e-6, atol=1e-8 * scale + roundoff)


coord = st.floats(-50.0, 50.0, allow_nan=False, allow_infinity=False)
points = st.lists(st.tuples(coord, coord), min_size=1, max_size=6).map(np.array)
discs = st.lists(st.tuples(st.floats(-30, 30), st.floats(-30, 30), st.floats(0.5, 10.0)),
                 min_size=1, max_size=4).map(
    lambda rows: [{"type": "disc", "centre": [x, y], "radius": r} for x, y, r in rows])


def _distances(q, obstacles):
    centres = np.array([ob["centre"] for ob in obstacles])
    return np.linalg.norm(q[:, None, :] - centres[None], axis=-1)


@given(q=points, m=st.sampled_from([1.0, 1.5, 2.0, 3.0]), beta=st.floats(0.2, 2.0),
       l_g=st.floats(5.0, 200.0), lam=st.floats(1.0, 100.0), alpha_g=st.floats(0.5, 10.0),
       conic=st.booleans(), printed=st.booleans(), goal=st.tuples(coord, coord))
@FAST
def test_exponential_attraction_is_minus_grad(q, m, beta, l_g, lam, alpha_g, conic, printed, goal):
    term = {"type": "exponential_attraction", "lambda": lam, "alpha_g": alpha_g, "beta": beta, "m": m,
            "l_g": l_g, "conic": conic, "printed_sign": printed}
    q = np.asarray(goal) + q * (l_g / 25.0)              # spread the points over about 3 L_g
    rho = np.linalg.norm(q - np.asarray(goal), axis=1)
    assume(np.all(rho > 0.05 * l_g))
    if conic:
        rho_star, _ = ref.attraction_peak(term)
        assume(np.all(np.abs(rho - rho_star) > 1e-3 * l_g))   # the conic join is only C1
    assert_conservative(lambda x: ref.exponential_attraction(x, goal, term),
                        lambda x: ref.exponential_attraction_potential(x, goal, term),
                        q, 1e-5 * l_g, lam * alpha_g / l_g)


@given(q=points, xi=st.floats(0.1, 10.0), m=st.sampled_from([1.0, 1.5, 2.0, 3.0]),
       goal=st.tuples(coord, coord))
@FAST
def test_classic_attraction_is_minus_grad(q, xi, m, goal):
    term = {"type": "classic_attraction", "xi": xi, "m": m}
    assume(np.all(np.linalg.norm(q - np.asarray(goal), axis=1) > 0.1))
    scale = m * xi * 100.0 ** (m - 1)
    assert_conservative(lambda x: ref.classic_attraction(x, goal, term),
                        lambda x: ref.classic_attraction_potential(x, goal, term), q, 1e-5, scale)


@given(q=points, c1=st.floats(0.1, 5.0), goal=st.tuples(coord, coord))
@FAST
def test_gamma_agent_position_part_is_minus_grad(q, c1, goal):
    term = {"type": "gamma_agent", "c1_gamma": c1, "c2_gamma": 0.0}
    zero = np.zeros_like(q)
    assert_conservative(lambda x: ref.gamma_agent(x, zero, goal, term),
                        lambda x: ref.gamma_agent_potential(x, goal, term), q, 1e-5, c1)


@given(q=points, obstacles=discs, n=st.sampled_from([1.5, 2.0, 3.0]), gamma=st.floats(0.5, 3.0),
       lam=st.floats(1.0, 100.0), fixed_l=st.one_of(st.none(), st.floats(2.0, 30.0)))
@FAST
def test_exponential_repulsion_is_minus_grad(q, obstacles, n, gamma, lam, fixed_l):
    term = {"type": "exponential_repulsion", "lambda": lam, "alpha_o": 1.0, "gamma": gamma, "n": n,
            "l_o": fixed_l}
    assume(np.all(_distances(q, obstacles) > 0.2))
    lengths = np.atleast_1d(ref.repulsion_length(np.array([ob["radius"] for ob in obstacles]), term))
    assert_conservative(lambda x: ref.exponential_repulsion(x, obstacles, term),
                        lambda x: ref.exponential_repulsion_potential(x, obstacles, term),
                        q, 1e-5, lam / lengths.min())


@given(q=points, obstacles=discs, eta=st.floats(0.1, 10.0), rho0=st.floats(2.0, 40.0))
@FAST
def test_khatib_is_minus_grad(q, obstacles, eta, rho0):
    term = {"type": "khatib_repulsion", "eta": eta, "rho0": rho0}
    rho = _distances(q, obstacles)
    assume(np.all(rho > 0.5) and np.all(np.abs(rho - rho0) > 1e-3))
    assert_conservative(lambda x: ref.khatib_repulsion(x, obstacles, term),
                        lambda x: ref.khatib_potential(x, obstacles, term), q, 1e-5, eta / rho0 ** 3)


@given(q=points, obstacles=discs, eta=st.floats(0.1, 10.0), goal=st.tuples(coord, coord))
@FAST
def test_paper_literal_is_minus_grad(q, obstacles, eta, goal):
    term = {"type": "paper_literal_repulsion", "eta": eta}
    rho = _distances(q, obstacles)
    rho_g = np.linalg.norm(q - np.asarray(goal), axis=1)[:, None]
    assume(np.all(rho > 0.5) and np.all(np.abs(rho - rho_g) > 1e-3))
    assert_conservative(lambda x: ref.paper_literal_repulsion(x, obstacles, goal, term),
                        lambda x: ref.paper_literal_potential(x, obstacles, goal, term),
                        q, 1e-5, eta / 100.0 ** 3)


@given(q=points, obstacles=discs, eta=st.floats(0.1, 10.0), rho0=st.floats(2.0, 40.0),
       kappa=st.sampled_from([1.0, 2.0, 3.0]), goal=st.tuples(coord, coord))
@FAST
def test_ge_cui_is_minus_grad(q, obstacles, eta, rho0, kappa, goal):
    term = {"type": "ge_cui_repulsion", "eta": eta, "rho0": rho0, "kappa": kappa}
    rho = _distances(q, obstacles)
    rho_g = np.linalg.norm(q - np.asarray(goal), axis=1)
    assume(np.all(rho > 0.5) and np.all(np.abs(rho - rho0) > 1e-3) and np.all(rho_g > 0.5))
    assert_conservative(lambda x: ref.ge_cui_repulsion(x, obstacles, goal, term),
                        lambda x: ref.ge_cui_potential(x, obstacles, goal, term),
                        q, 1e-5, eta / rho0 ** 3)


swarm = st.lists(st.tuples(st.floats(0.0, 12.0), st.floats(0.0, 12.0)), min_size=2, max_size=5).map(np.array)


@given(q=swarm, c1=st.floats(0.1, 2.0), h=st.sampled_from([0.2, 0.5, 0.9]),
       ab=st.sampled_from([(5.0, 5.0), (1.0, 5.0), (2.0, 3.0)]))
@SLOWER
def test_formation_gradient_part_is_minus_grad_of_pair_potential(q, c1, h, ab):
    term = formation_term(c1=c1, c2=0.0, h=h, a=ab[0], b=ab[1])
    i, j = np.triu_indices(len(q), k=1)
    dist = np.linalg.norm(q[j] - q[i], axis=1)
    assume(np.all(dist > 0.3) and np.all(np.abs(dist - R) > 1e-2))
    step = 2e-5
    f = ref.formation(q, np.zeros_like(q), term)
    grad = np.zeros_like(q)
    for a in range(q.shape[0]):
        for d in range(q.shape[1]):
            e = np.zeros_like(q)
            e[a, d] = step
            plus, minus = ref.formation_potential(q + e, term), ref.formation_potential(q - e, term)
            grad[a, d] = (plus - minus) / (2 * step)
    np.testing.assert_allclose(f, -grad, rtol=1e-6, atol=1e-7 * c1 * max(ab))


# ---------------------------------------------------------------------------
# Invariants of the formation term
# ---------------------------------------------------------------------------

big_swarm = st.integers(2, 9).flatmap(lambda n: st.tuples(
    st.lists(st.tuples(st.floats(0.0, 20.0), st.floats(0.0, 20.0)), min_size=n, max_size=n).map(np.array),
    st.lists(st.tuples(st.floats(-5.0, 5.0), st.floats(-5.0, 5.0)), min_size=n, max_size=n).map(np.array),
))


@given(state=big_swarm, shift=st.tuples(st.floats(-1e3, 1e3), st.floats(-1e3, 1e3)),
       drift=st.tuples(st.floats(-10.0, 10.0), st.floats(-10.0, 10.0)), data=st.data())
@FAST
def test_formation_invariants(state, shift, drift, data):
    q, p = state
    term = formation_term(c1=0.5, c2=math.sqrt(2.0))
    u = ref.formation(q, p, term)
    np.testing.assert_allclose(u.sum(axis=0), 0.0, atol=1e-10)
    # Translating the swarm or adding a common velocity changes nothing.
    np.testing.assert_allclose(ref.formation(q + np.asarray(shift), p, term), u, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(ref.formation(q, p + np.asarray(drift), term), u, rtol=1e-9, atol=1e-9)
    # Relabelling agents relabels the controls.
    perm = np.array(data.draw(st.permutations(range(len(q)))))
    np.testing.assert_allclose(ref.formation(q[perm], p[perm], term), u[perm], rtol=1e-12, atol=1e-12)


def test_formation_neighbour_cutoff_is_strict():
    term = formation_term()
    q = np.array([[0.0, 0.0], [R, 0.0]])
    np.testing.assert_array_equal(ref.formation(q, np.array([[1.0, 0.0], [0.0, 0.0]]), term), 0.0)


def test_formation_works_in_3d():
    q = np.array([[0.0, 0.0, 0.0], [5.0, 0.0, 0.0], [0.0, 0.0, 6.0]])
    u = ref.formation(q, np.zeros_like(q), formation_term())
    assert u.shape == (3, 3)
    np.testing.assert_allclose(u.sum(axis=0), 0.0, atol=1e-12)
    np.testing.assert_allclose(u[0], [-3.631804 * 2.672612, 0.0, -2.148122 * 2.797514], rtol=1e-5)


# ---------------------------------------------------------------------------
# Non-conservative obstacle terms
# ---------------------------------------------------------------------------

def test_velocity_repulsion_is_dissipative():
    term = r1_term("velocity_repulsion")
    obstacles = [{"type": "disc", "centre": [0.0, 0.0], "radius": 5.0}]
    q = np.array([[5.0, 0.0], [5.0, 0.0], [5.0, 0.0], [10.0, 0.0]])
    p = np.array([[-2.0, 1.0], [2.0, 1.0], [0.0, 3.0], [-2.0, 0.0]])
    f = ref.velocity_repulsion(q, p, obstacles, term)
    np.testing.assert_allclose(f[0], [4.0 * 2.0, 0.0])            # w = 1 at the surface
    np.testing.assert_array_equal(f[1:3], 0.0)                      # moving away or tangentially
    w = math.exp(-2.0 * ((10 / 10) ** 2 - (5 / 10) ** 2))
    np.testing.assert_allclose(f[3], [4.0 * 2.0 * w, 0.0])
    assert np.all(np.einsum("nd,nd->n", f, p) <= 0)


def test_beta_agent_geometry():
    term = {"type": "beta_agents", "c1_beta": 1.0, "c2_beta": 1.0, "d_prime": 4.2, "r_prime": 5.04,
            "h": 0.9, "epsilon": EPS}
    obstacles = [{"type": "disc", "centre": [0.0, 0.0], "radius": 5.0}]
    # The AUV is 3 m from the surface, moving toward it along the normal: p_hat = 0.
    q = np.array([[8.0, 0.0]])
    p = np.array([[-1.0, 0.0]])
    u = ref.beta_agents(q, p, obstacles, term)
    d_beta = ref.sigma_norm_scalar(4.2, EPS)
    expected = (1.0 * ref.phi_beta(sep(3.0), d_beta, 0.9) * ref.sigma_grad(np.array([-3.0, 0.0]), EPS)
                + 1.0 * 1.0 * (np.zeros(2) - p[0]))
    np.testing.assert_allclose(u[0], expected, rtol=1e-12)
    assert u[0, 0] > 0                                              # pushed away from the obstacle
    # Far beyond r' the term vanishes.
    np.testing.assert_array_equal(ref.beta_agents(np.array([[20.0, 0.0]]), p, obstacles, term), 0.0)
    # A tangential velocity is kept, scaled by mu.
    u = ref.beta_agents(np.array([[8.0, 0.0]]), np.array([[0.0, 2.0]]), obstacles, term)
    np.testing.assert_allclose(u[0, 1], 1.0 * (5.0 / 8.0 * 2.0 - 2.0), rtol=1e-12)


# ---------------------------------------------------------------------------
# control() and simulate()
# ---------------------------------------------------------------------------

def test_control_sums_terms_in_order():
    spec = ref.r1_spec()
    q0, p0 = ref.paper_initial_state()
    q0 = q0 + np.array([60.0, 80.0])                            # bring the obstacles into play
    goal, obstacles = spec["target"]["position"], spec["obstacles"]
    t = {term["type"]: term for term in spec["terms"]}
    expected = (ref.formation(q0, p0, t["formation"])
                + ref.exponential_repulsion(q0, obstacles, t["exponential_repulsion"])
                + ref.velocity_repulsion(q0, p0, obstacles, t["velocity_repulsion"])
                + ref.exponential_attraction(q0, goal, t["exponential_attraction"])
                + ref.damping(p0, t["damping"]))
    np.testing.assert_array_equal(ref.control(q0, p0, spec), expected)
    with pytest.raises(ValueError):
        ref.control(q0, p0, {"terms": [{"type": "nonsense"}]})


def test_damping_only_decays_geometrically():
    c, dt, steps = 0.7, 0.02, 200
    spec = {"dim": 2, "dt": dt, "v_max": None, "obstacles": [], "terms": [{"type": "damping", "c2_gamma": c}]}
    q0 = np.array([[1.0, 2.0], [-3.0, 0.5]])
    p0 = np.array([[1.5, -0.5], [0.0, 2.0]])
    out = ref.simulate(q0, p0, spec, steps)
    r = 1.0 - dt * c
    k = np.arange(steps + 1)
    np.testing.assert_allclose(out["p"], r ** k[:, None, None] * p0, rtol=1e-12)
    geometric = r * (1.0 - r ** k) / (1.0 - r)                   # sum_{j=1..k} r^j
    np.testing.assert_allclose(out["q"], q0 + dt * geometric[:, None, None] * p0, rtol=1e-11, atol=1e-12)
    np.testing.assert_allclose(out["u"], -c * out["p"], rtol=1e-15)


def test_free_particle_moves_in_a_straight_line():
    dt, steps = 0.05, 100
    spec = {"dim": 3, "dt": dt, "v_max": None, "terms": []}
    q0 = np.array([[0.0, 1.0, 2.0], [5.0, 5.0, 5.0]])
    p0 = np.array([[1.0, -2.0, 0.5], [0.0, 0.0, 0.0]])
    out = ref.simulate(q0, p0, spec, steps, record_every=10)
    k = np.arange(0, steps + 1, 10)
    np.testing.assert_array_equal(out["p"], np.broadcast_to(p0, out["p"].shape))
    np.testing.assert_array_equal(out["u"], 0.0)
    np.testing.assert_allclose(out["q"], q0 + (k * dt)[:, None, None] * p0, rtol=1e-13, atol=1e-13)
    np.testing.assert_allclose(out["t"], k * dt)


def test_recording_frames_and_u_at_frame_state():
    spec = ref.r1_spec()
    q0, p0 = ref.paper_initial_state()
    out = ref.simulate(q0, p0, spec, steps=10, record_every=3)
    np.testing.assert_allclose(out["t"], [0.0, 0.06, 0.12, 0.18])
    assert out["q"].shape == out["p"].shape == out["u"].shape == (4, 10, 2)
    for f in range(4):
        np.testing.assert_array_equal(out["u"][f], ref.control(out["q"][f], out["p"][f], spec))
    np.testing.assert_array_equal(out["q"][0], q0)
    assert ref.simulate(q0, p0, spec, steps=9, record_every=3)["t"].shape == (4,)   # includes step 9
    # One step by hand: semi-implicit Euler.
    one = ref.simulate(q0, p0, spec, steps=1)
    p1 = p0 + spec["dt"] * ref.control(q0, p0, spec)
    np.testing.assert_array_equal(one["p"][1], p1)
    np.testing.assert_array_equal(one["q"][1], q0 + spec["dt"] * p1)


def test_speed_cap():
    spec = dict(ref.r1_spec(), v_max=2.0)
    q0, p0 = ref.paper_initial_state()
    out = ref.simulate(q0, p0, spec, steps=50, record_every=1)
    speeds = np.linalg.norm(out["p"][1:], axis=-1)
    assert np.all(speeds <= 2.0 + 1e-12)
    # The cap acts after the velocity update and before the position update.
    u0 = ref.control(q0, p0, spec)
    p1 = p0 + spec["dt"] * u0
    s = np.linalg.norm(p1, axis=1, keepdims=True)
    p1 = np.where(s > 2.0, 2.0 * p1 / s, p1)
    np.testing.assert_allclose(out["p"][1], p1, rtol=1e-14)
    np.testing.assert_allclose(out["q"][1], q0 + spec["dt"] * p1, rtol=1e-14)
