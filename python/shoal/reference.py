"""NumPy reference implementation of the Shoal model (the test oracle).

This module is a line-by-line transcription of Shoal's model (docs/model.md) and is meant to be
read beside it. Each function implements one formula and its docstring names
the section of docs/model.md. It aims to be obviously correct, not fast. Pairs are
dense O(N^2) and obstacles dense O(N M). The Rust engine (``shoal._core``) is
tested against it.

Conventions
-----------
* SI units: metres, seconds, accelerations in m/s^2, potentials in m^2/s^2.
* ``q``, ``p``: positions and velocities, float arrays of shape ``(N, D)``
  (D = 2, or 3 where a formula allows it). Forces and controls are ``(N, D)``.
* ``term``: one entry of ``spec["terms"]``, a dict whose field names are the
  ones in the world description (shoal.Scenario.world) (``c1_alpha``, ``lambda``, ``l_g``, ...).
* ``obstacles``: a list of obstacle dicts as in a world description, e.g.
  ``{"type": "disc", "centre": [...], "radius": R}`` (in 3-D a "disc" is a ball), ``box``,
  ``polygon``, ``wall``, ``pillar``, ``seabed``, ``surface`` (docs/obstacles.md). Term functions
  take them where they are at the time of evaluation (obstacles_at), "velocity" being their
  velocity then.
* rho_g = |q_i - g| and n_RG = (g - q_i)/rho_g (unit vector from AUV to goal).
  rho_k = max(0, R_ref,k + delta_k) and a_hat = n_hat_k, the signed distance to obstacle k's surface
  and its outward normal (closest). For a disc rho_k = |q_i - o_k| and a_hat = (q_i - o_k)/rho_k.
  A unit vector of a zero vector is taken as 0. This gives zero force where
  the model defines it (exponential repulsion at an obstacle centre, any
  attraction at the goal).

This module does not import the compiled core, so it can be used without a
Rust build. It needs SciPy only for psi_alpha.
"""

from __future__ import annotations

import itertools
import math
from typing import Any, Mapping, Sequence

import numpy as np

Term = Mapping[str, Any]
Obstacles = Sequence[Mapping[str, Any]]

__all__ = [
    "sigma_norm", "sigma_norm_scalar", "sigma_grad", "sigma1", "sigma1_vec", "bump",
    "phi", "phi_alpha", "psi_alpha", "phi_beta",
    "formation", "formation_potential",
    "attraction_peak", "attraction_magnitude", "attraction_potential",
    "exponential_attraction", "exponential_attraction_potential",
    "critical_damping",
    "classic_attraction", "classic_attraction_potential",
    "gamma_agent", "gamma_agent_potential", "damping",
    "repulsion_length", "repulsion_magnitude", "repulsion_potential",
    "exponential_repulsion", "exponential_repulsion_potential",
    "velocity_repulsion",
    "khatib_repulsion", "khatib_potential",
    "paper_literal_repulsion", "paper_literal_potential",
    "ge_cui_repulsion", "ge_cui_potential",
    "beta_agents",
    "braking_curve", "vasarhelyi_repulsion", "vasarhelyi_friction", "vasarhelyi_shill", "vasarhelyi_target",
    "vasarhelyi",
    "DEFAULT_SCALE", "reference_radius", "obstacle_anchor", "obstacle_motion", "obstacle_at", "obstacles_at", "closest",
    "winding_number",
    "control", "initial_headings", "vehicle_step",
    "remus_mass", "remus_coriolis", "remus_lift", "remus_forces", "remus_derivative", "remus_rk4",
    "remus_trim_speed", "remus_revolutions", "remus_initial_state", "remus_autopilot", "remus_actuate", "remus_step", "current_velocity", "gridded_velocity", "escape_state", "escape_update", "simulate",
    "splitmix64", "acoustic_uniform", "acoustic_normal", "acoustic_state", "acoustic_update",
    "paper_initial_state", "decelerate_b", "decelerate_c", "r1_spec",
    "PAPER_OBSTACLE_CENTRES", "PAPER_VX0", "PAPER_VY0", "R1_DURATION",
]


def _scalar(x: np.ndarray) -> Any:
    """Return a 0-d array as a NumPy scalar and leave other arrays as they are."""
    return x[()] if isinstance(x, np.ndarray) and x.ndim == 0 else x


def _inverse(x: np.ndarray) -> np.ndarray:
    """Return 1/x, with 0 where x == 0. Use it only where the result is masked out at x == 0."""
    x = np.asarray(x, dtype=float)
    return np.divide(1.0, x, out=np.zeros_like(x), where=x != 0)


def _unit(v: np.ndarray, norm: np.ndarray) -> np.ndarray:
    """Compute v / norm over the last axis, taking 0 where norm == 0. Shapes (..., D) and (...)."""
    norm = norm[..., None]
    return np.divide(v, norm, out=np.zeros_like(v), where=norm > 0)


# ---------------------------------------------------------------------------
# 3.1  sigma-norm, sigma1, bump function, action functions
# ---------------------------------------------------------------------------

def sigma_norm(z: np.ndarray, epsilon: float) -> np.ndarray:
    """Compute the sigma-norm of §3.1 (paper Eq. 6, corrected).

    ||z||_sigma = (1/eps)[sqrt(1 + eps ||z||^2) - 1].

    z: (..., D) in m. Returns (...). Note that the sigma-norm is not dimensionally homogeneous.
    """
    z = np.asarray(z, dtype=float)
    return _scalar((np.sqrt(1.0 + epsilon * np.sum(z * z, axis=-1)) - 1.0) / epsilon)


def sigma_norm_scalar(x: Any, epsilon: float) -> Any:
    """Compute the sigma-norm of scalar(s) x (§3.1). Keeps the shape of x.

    For example, r_alpha = sigma_norm_scalar(r, eps).
    """
    x = np.asarray(x, dtype=float)
    return _scalar((np.sqrt(1.0 + epsilon * x * x) - 1.0) / epsilon)


def sigma_grad(z: np.ndarray, epsilon: float) -> np.ndarray:
    """Compute sigma_eps(z) = grad ||z||_sigma = z / sqrt(1 + eps ||z||^2) (§3.1). (..., D) -> (..., D).

    This is also n_ij (z = q_j - q_i) and n_hat_k (z = q_hat_k - q_i).
    """
    z = np.asarray(z, dtype=float)
    return z / np.sqrt(1.0 + epsilon * np.sum(z * z, axis=-1, keepdims=True))


def sigma1(x: Any) -> Any:
    """Compute the scalar sigma1(x) = x / sqrt(1 + x^2) of §3.1. Keeps the shape of x."""
    x = np.asarray(x, dtype=float)
    return _scalar(x / np.sqrt(1.0 + x * x))


def sigma1_vec(z: np.ndarray) -> np.ndarray:
    """Compute the gamma-agent's vector sigma1(z) = z / sqrt(1 + ||z||^2) (§3.4). (..., D) -> (..., D)."""
    z = np.asarray(z, dtype=float)
    return z / np.sqrt(1.0 + np.sum(z * z, axis=-1, keepdims=True))


def bump(z: Any, h: float) -> Any:
    """Compute the bump function rho_h(z) of §3.1 (paper Eq. 7, corrected). Keeps the shape of z.

    rho_h(z) = 1 on [0, h), 1/2 [1 + cos(pi (z - h)/(1 - h))] on [h, 1], and 0 otherwise
    (including z < 0). The case h = 1 has an empty middle interval, so rho_1 is the indicator
    of [0, 1).
    """
    z = np.asarray(z, dtype=float)
    out = np.where((z >= 0.0) & (z < h), 1.0, 0.0)
    if h < 1.0:
        middle = (z >= h) & (z <= 1.0)
        out = np.where(middle, 0.5 * (1.0 + np.cos(np.pi * (z - h) / (1.0 - h))), out)
    return _scalar(out)


def phi(z: Any, a: float, b: float) -> Any:
    """Compute the uneven sigmoid phi of §3.1 (paper Eq. 10, corrected).

    phi(z) = 1/2 [(a+b) sigma1(z+c) + (a-b)] with c = |a-b|/sqrt(4ab).

    Requires 0 < a <= b. phi(0) = 0 and phi takes values in (-b, a).
    """
    c = abs(a - b) / math.sqrt(4.0 * a * b)
    z = np.asarray(z, dtype=float)
    return _scalar(0.5 * ((a + b) * np.asarray(sigma1(z + c)) + (a - b)))


def phi_alpha(z: Any, r_alpha: float, d_alpha: float, h: float, a: float, b: float) -> Any:
    """Compute the truncated action phi_alpha(z) = rho_h(z / r_alpha) phi(z - d_alpha) of §3.1 (Eq. 9).

    z is a sigma-norm (sigma-units). The result is 0 for z >= r_alpha.
    """
    z = np.asarray(z, dtype=float)
    return _scalar(np.asarray(bump(z / r_alpha, h)) * np.asarray(phi(z - d_alpha, a, b)))


def psi_alpha(z: Any, r_alpha: float, d_alpha: float, h: float, a: float, b: float) -> Any:
    """Compute the pair potential psi_alpha(z) = int_{d_alpha}^{z} phi_alpha(s) ds (§3.1). Shape of z.

    The integral uses scipy.integrate.quad. Since phi_alpha = 0 beyond r_alpha, both limits are
    clipped to r_alpha, and the range is split at the bump's knot h r_alpha so that each piece is
    analytic. psi_alpha >= 0, psi_alpha(d_alpha) = 0, and psi_alpha is constant for z >= r_alpha.
    """
    from scipy import integrate   # imported here: SciPy is only a test dependency of the package

    def integrand(s: float) -> float:
        return float(phi_alpha(s, r_alpha, d_alpha, h, a, b))

    def one(zz: float) -> float:
        lo, hi = min(d_alpha, r_alpha), min(zz, r_alpha)
        knots = [lo, hi]
        knot = h * r_alpha
        if min(lo, hi) < knot < max(lo, hi):
            knots.insert(1, knot)
        total = 0.0
        for x0, x1 in zip(knots[:-1], knots[1:]):
            val, _err = integrate.quad(integrand, x0, x1, epsabs=1e-13, epsrel=1e-12, limit=200)
            total += val
        return total

    z = np.asarray(z, dtype=float)
    return _scalar(np.vectorize(one, otypes=[float])(z))


def phi_beta(z: Any, d_beta: float, h: float) -> Any:
    """Compute the beta-agent action phi_beta(z) = rho_h(z / d_beta) [sigma1(z - d_beta) - 1] (§3.4).

    z and d_beta are sigma-norms. The result is <= 0 (repulsive) and 0 for z >= d_beta.
    """
    z = np.asarray(z, dtype=float)
    return _scalar(np.asarray(bump(z / d_beta, h)) * (np.asarray(sigma1(z - d_beta)) - 1.0))


# ---------------------------------------------------------------------------
# 3.1  Formation term u^alpha (Olfati-Saber Algorithm 1, paper Eq. 12)
# ---------------------------------------------------------------------------

def _alpha_constants(term: Term) -> tuple[float, float]:
    """Return (r_alpha, d_alpha) = (||r||_sigma, ||d||_sigma) for a formation term (§3.1)."""
    eps = term["epsilon"]
    return float(sigma_norm_scalar(term["r"], eps)), float(sigma_norm_scalar(term["d"], eps))


def formation(q: np.ndarray, p: np.ndarray, term: Term) -> np.ndarray:
    """Compute the formation control u^alpha of §3.1 (Eq. 12, corrected). q, p: (N, D) -> (N, D), m/s^2.

    u_i = c1a sum_{j in N_i} phi_alpha(||q_j - q_i||_sigma) n_ij + c2a sum_{j in N_i} a_ij (p_j - p_i),
    where n_ij = sigma_eps(q_j - q_i), a_ij = rho_h(||q_j - q_i||_sigma / r_alpha) and
    N_i = {j != i : ||q_j - q_i|| < r}.
    """
    q = np.asarray(q, dtype=float)
    p = np.asarray(p, dtype=float)
    eps, h, a, b = term["epsilon"], term["h"], term["a"], term["b"]
    r_alpha, d_alpha = _alpha_constants(term)

    q_ij = q[None, :, :] - q[:, None, :]            # (N, N, D): [i, j] = q_j - q_i
    p_ij = p[None, :, :] - p[:, None, :]            # (N, N, D): [i, j] = p_j - p_i
    dist = np.linalg.norm(q_ij, axis=-1)            # (N, N) Euclidean separation, m
    neighbour = (dist < term["r"]) & ~np.eye(len(q), dtype=bool)

    z = np.asarray(sigma_norm(q_ij, eps))           # (N, N) ||q_j - q_i||_sigma
    n_ij = sigma_grad(q_ij, eps)                    # (N, N, D)
    a_ij = np.asarray(bump(z / r_alpha, h))         # (N, N) adjacency
    phi_ij = np.asarray(phi_alpha(z, r_alpha, d_alpha, h, a, b))

    w_grad = np.where(neighbour, phi_ij, 0.0)[..., None]
    w_cons = np.where(neighbour, a_ij, 0.0)[..., None]
    gradient_part = np.sum(w_grad * n_ij, axis=1)
    consensus_part = np.sum(w_cons * p_ij, axis=1)
    return term["c1_alpha"] * gradient_part + term["c2_alpha"] * consensus_part


def formation_potential(q: np.ndarray, term: Term) -> float:
    """Compute the collective potential V(q) = c1a sum_{i<j} psi_alpha(||q_j - q_i||_sigma) (§3.1).

    q: (N, D). Returns a float in m^2/s^2.

    The gradient part of formation() equals -grad_{q_i} V. psi_alpha is constant beyond r,
    so the strict neighbour cut-off does not change the gradient.
    """
    q = np.asarray(q, dtype=float)
    r_alpha, d_alpha = _alpha_constants(term)
    i, j = np.triu_indices(len(q), k=1)
    z = np.asarray(sigma_norm(q[j] - q[i], term["epsilon"]))
    psi = np.asarray(psi_alpha(z, r_alpha, d_alpha, term["h"], term["a"], term["b"]))
    return float(term["c1_alpha"] * np.sum(psi))


# ---------------------------------------------------------------------------
# 3.3  Target term: exponential attraction with a conic far field, damping
# ---------------------------------------------------------------------------

def _goal_geometry(q: np.ndarray, target_position: Any) -> tuple[np.ndarray, np.ndarray]:
    """Return rho_g (N,) in m and n_RG = (g - q_i)/rho_g (N, D), with n_RG = 0 at the goal (§1)."""
    q = np.asarray(q, dtype=float)
    to_goal = np.asarray(target_position, dtype=float) - q
    rho_g = np.linalg.norm(to_goal, axis=-1)
    return rho_g, _unit(to_goal, rho_g)


def attraction_peak(term: Term) -> tuple[float, float]:
    """Return (rho*, f*) for an exponential attraction term (§3.3). rho* in m, f* in m/s^2.

    rho* = s* l_g with s* = ((m-1)/(beta m))^(1/m), the radius of peak force, and f* = f(rho*).
    For m = 1, s* = 0 (the force is already largest at the goal).
    """
    m, beta, l_g = term["m"], term["beta"], term["l_g"]
    if m < 1.0:
        raise ValueError("the conic continuation needs m >= 1")
    s_star = ((m - 1.0) / (beta * m)) ** (1.0 / m)
    rho_star = s_star * l_g
    f_star = _well_force(rho_star, term)
    return rho_star, float(f_star)


def _well_force(rho: Any, term: Term) -> Any:
    """Compute the well's radial force lambda alpha_g beta m rho^(m-1) L^-m exp(-beta (rho/L)^m)."""
    lam, alpha_g, beta, m, l_g = term["lambda"], term["alpha_g"], term["beta"], term["m"], term["l_g"]
    rho = np.asarray(rho, dtype=float)
    return lam * alpha_g * beta * m * rho ** (m - 1.0) * l_g ** (-m) * np.exp(-beta * (rho / l_g) ** m)


def _well_potential(rho: Any, term: Term) -> Any:
    """Compute the corrected well lambda alpha_g [1 - exp(-beta (rho/L)^m)], in m^2/s^2."""
    lam, alpha_g, beta, m, l_g = term["lambda"], term["alpha_g"], term["beta"], term["m"], term["l_g"]
    rho = np.asarray(rho, dtype=float)
    return lam * alpha_g * -np.expm1(-beta * (rho / l_g) ** m)


def attraction_magnitude(rho: Any, term: Term) -> Any:
    """Compute the force magnitude f(rho_g) of §3.3 in m/s^2. Keeps the shape of rho.

    f = lambda alpha_g beta m rho^(m-1) L_g^-m exp(-beta (rho/L_g)^m), replaced by f* = f(rho*)
    for rho > rho* when term["conic"]. With printed_sign=False the force is f n_RG, and with
    printed_sign=True it is -f n_RG. f(0) = 0 for m > 1.
    """
    rho = np.asarray(rho, dtype=float)
    f = _well_force(rho, term)
    if term.get("conic", False):
        rho_star, f_star = attraction_peak(term)
        f = np.where(rho > rho_star, f_star, f)
    return _scalar(np.asarray(f, dtype=float))


def attraction_potential(rho: Any, term: Term) -> Any:
    """Compute the attraction potential U_att(rho_g) of §3.3 in m^2/s^2, so that force = -grad U.

    Corrected (printed_sign=False): U = lambda alpha_g [1 - exp(-beta (rho/L)^m)] for rho <= rho*,
    continued as U(rho*) + f* (rho - rho*) beyond when conic. Printed sign (the paper's literal
    U = lambda alpha_g exp(-beta (rho/L)^m)): U_printed = lambda alpha_g - U_corrected, with the
    same conic continuation, negated.
    """
    rho = np.asarray(rho, dtype=float)
    u = _well_potential(rho, term)
    if term.get("conic", False):
        rho_star, f_star = attraction_peak(term)
        u = np.where(rho > rho_star, _well_potential(rho_star, term) + f_star * (rho - rho_star), u)
    if term.get("printed_sign", False):
        u = term["lambda"] * term["alpha_g"] - u
    return _scalar(np.asarray(u, dtype=float))


def exponential_attraction(q: np.ndarray, target_position: Any, term: Term) -> np.ndarray:
    """Compute F_att,i = f(rho_g,i) n_RG,i (§3.3), or -f n_RG with printed_sign. q: (N, D) -> (N, D), m/s^2.

    The force is 0 at the goal.
    """
    rho_g, n_rg = _goal_geometry(q, target_position)
    sign = -1.0 if term.get("printed_sign", False) else 1.0
    return sign * np.asarray(attraction_magnitude(rho_g, term))[:, None] * n_rg


def exponential_attraction_potential(q: np.ndarray, target_position: Any, term: Term) -> np.ndarray:
    """Compute U_att(rho_g,i) for each agent (§3.3). q: (N, D). Returns (N,) in m^2/s^2."""
    rho_g, _ = _goal_geometry(q, target_position)
    return np.asarray(attraction_potential(rho_g, term), dtype=float)


def critical_damping(term: Term) -> float:
    """Return the default c2_gamma = 2 sqrt(k_near), k_near = lambda alpha_g beta m / L_g^2 (§3.3), in 1/s.

    k_near is the goal stiffness for m = 2.
    """
    k_near = term["lambda"] * term["alpha_g"] * term["beta"] * term["m"] / term["l_g"] ** 2
    return 2.0 * math.sqrt(k_near)


def damping(p: np.ndarray, term: Term) -> np.ndarray:
    """Compute the absolute damping -c2_gamma p_i (§3.3; missing from the paper). p: (N, D) -> (N, D)."""
    return -term["c2_gamma"] * np.asarray(p, dtype=float)


# ---------------------------------------------------------------------------
# 3.4  Optional target terms: classic attraction, Olfati-Saber gamma-agent
# ---------------------------------------------------------------------------

def classic_attraction(q: np.ndarray, target_position: Any, term: Term) -> np.ndarray:
    """Compute the classic attraction F = m xi rho_g^(m-1) n_RG (§3.4, Eqs. 14-15). (N, D); 0 at the goal."""
    rho_g, n_rg = _goal_geometry(q, target_position)
    m, xi = term["m"], term["xi"]
    return (m * xi * rho_g ** (m - 1.0))[:, None] * n_rg


def classic_attraction_potential(q: np.ndarray, target_position: Any, term: Term) -> np.ndarray:
    """Compute the classic attraction potential U = xi rho_g^m (§3.4). Returns (N,)."""
    rho_g, _ = _goal_geometry(q, target_position)
    return term["xi"] * rho_g ** term["m"]


def gamma_agent(q: np.ndarray, p: np.ndarray, target_position: Any, term: Term) -> np.ndarray:
    """Compute the gamma-agent u = -c1g sigma1(q_i - g) - c2g p_i with p_r = 0 (§3.4). Returns (N, D)."""
    z = np.asarray(q, dtype=float) - np.asarray(target_position, dtype=float)
    return -term["c1_gamma"] * sigma1_vec(z) - term["c2_gamma"] * np.asarray(p, dtype=float)


def gamma_agent_potential(q: np.ndarray, target_position: Any, term: Term) -> np.ndarray:
    """Compute c1g [sqrt(1 + ||q_i - g||^2) - 1], whose -grad is the gamma-agent's c1g part. Returns (N,)."""
    z = np.asarray(q, dtype=float) - np.asarray(target_position, dtype=float)
    return term["c1_gamma"] * (np.sqrt(1.0 + np.sum(z * z, axis=-1)) - 1.0)


# ---------------------------------------------------------------------------
# 3.2  Obstacle term: exponential repulsion and the velocity term
# ---------------------------------------------------------------------------

# Obstacle geometry (docs/obstacles.md). Every shape gives, at a point q, the signed distance delta to
# its surface (m, negative inside) and the outward unit normal n_hat there, and has a reference radius
# R_ref (m). The obstacle terms use rho = max(0, R_ref + delta) and a_hat = n_hat. For a disc (and a
# pillar's side) rho is computed as the distance from the centre (axis), which it equals.
# z is up (3-D): the sea surface is z = 0, a depth h is z = -h.

DEFAULT_SCALE = 5.0   # m, R_ref of every shape with flat faces (boxes, polygons, walls, planes) without "scale"


def reference_radius(ob: Mapping[str, Any]) -> float:
    """Return R_ref (m): a disc's or pillar's radius, else ob["scale"]."""
    kind = ob.get("type", "disc")
    if kind in ("disc", "pillar"):
        return float(ob["radius"])
    return float(ob.get("scale", DEFAULT_SCALE))


def obstacle_anchor(ob: Mapping[str, Any], dim: int) -> np.ndarray:
    """Return the point (D,) in m that a moving obstacle's velocity or waypoints move.

    It is a disc's centre, a box's centre, the centre of a polygon's or wall's bounding box, a pillar's
    axis at the middle of its z range (z = 0 without one), and (0, 0, -depth) for the seabed or surface.
    """
    kind = ob.get("type", "disc")
    if kind == "disc":
        return np.array(ob["centre"], dtype=float)
    if kind == "box":
        return 0.5 * (np.array(ob["min"], dtype=float) + np.array(ob["max"], dtype=float))
    if kind in ("polygon", "wall"):
        v = np.array(ob["vertices" if kind == "polygon" else "points"], dtype=float)
        return 0.5 * (v.min(axis=0) + v.max(axis=0))
    if kind == "pillar":
        lo, hi = ob.get("z_min"), ob.get("z_max")
        mid = 0.5 * (lo + hi) if lo is not None and hi is not None else 0.0
        return np.array([ob["centre"][0], ob["centre"][1], mid], dtype=float)
    return np.array([0.0] * (dim - 1) + [-float(ob.get("depth", 0.0))])


def _translated(ob: Mapping[str, Any], shift: np.ndarray) -> dict[str, Any]:
    """Return a copy of obstacle ob with its geometry moved by shift (D,) m."""
    out = dict(ob)
    kind = ob.get("type", "disc")
    if kind == "disc":
        out["centre"] = (np.asarray(ob["centre"], dtype=float) + shift).tolist()
    elif kind == "box":
        out["min"] = (np.asarray(ob["min"], dtype=float) + shift).tolist()
        out["max"] = (np.asarray(ob["max"], dtype=float) + shift).tolist()
    elif kind in ("polygon", "wall"):
        key = "vertices" if kind == "polygon" else "points"
        out[key] = (np.asarray(ob[key], dtype=float) + shift).tolist()
    elif kind == "pillar":
        out["centre"] = (np.asarray(ob["centre"], dtype=float) + shift[:2]).tolist()
        for key in ("z_min", "z_max"):
            if ob.get(key) is not None:
                out[key] = float(ob[key]) + float(shift[2])
    return out


def obstacle_motion(ob: Mapping[str, Any], t: float, dim: int) -> tuple[np.ndarray, np.ndarray]:
    """Return (anchor (D,) m, velocity (D,) m/s) of obstacle ob at time t (s).

    The anchor (obstacle_anchor) moves at the constant ob["velocity"], or follows ob["waypoints"]
    = [[t_k, position_k (D)], ...], linearly between rows and held (velocity 0) before the first and
    after the last row; without either it stays where it is written.
    """
    velocity, waypoints = ob.get("velocity"), ob.get("waypoints")
    a0 = obstacle_anchor(ob, dim)
    if waypoints is not None:
        rows = np.asarray(waypoints, dtype=float)
        times, at = rows[:, 0], rows[:, 1:]
        if t <= times[0]:
            return at[0], np.zeros(dim)
        if t >= times[-1]:
            return at[-1], np.zeros(dim)
        k = int(np.searchsorted(times, t, side="right")) - 1   # t_k <= t < t_k+1
        v = (at[k + 1] - at[k]) / (times[k + 1] - times[k])
        return at[k] + v * (t - times[k]), v
    v = np.zeros(dim) if velocity is None else np.asarray(velocity, dtype=float)
    return a0 + v * t, v


def obstacle_at(ob: Mapping[str, Any], t: float, dim: int) -> dict[str, Any]:
    """Return obstacle ob where it is at time t (s), with "velocity" its velocity then (m/s).

    The shape as written moves rigidly with its anchor (obstacle_motion). A fixed obstacle is returned as is.
    """
    if ob.get("velocity") is None and ob.get("waypoints") is None:
        return dict(ob)
    a, v = obstacle_motion(ob, t, dim)
    out = _translated(ob, a - obstacle_anchor(ob, dim))
    out.pop("waypoints", None)
    out["velocity"] = v.tolist()
    return out


def obstacles_at(obstacles: Obstacles, t: float, dim: int) -> list[dict[str, Any]]:
    """Return every obstacle where it is at time t (s) (obstacle_at)."""
    return [obstacle_at(ob, t, dim) for ob in obstacles]


def _axis(dim: int, k: int, sign: Any) -> np.ndarray:
    """Return sign * e_k, with sign of shape (N,) or scalar, as (N, D) or (D,)."""
    sign = np.asarray(sign, dtype=float)
    e = np.zeros(sign.shape + (dim,))
    e[..., k] = sign
    return e


def _segments(q: np.ndarray, a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Return, for points q (N, D) and segments a_j -> b_j (E, D): the closest point of the nearest
    segment (N, D), its distance (N,) and its index (N,) (ties: the lowest)."""
    e = b - a                                                       # (E, D)
    len2 = np.sum(e * e, axis=-1)
    s = np.einsum("ned,ed->ne", q[:, None, :] - a[None], e) * _inverse(len2)[None, :]
    c = a[None] + np.clip(s, 0.0, 1.0)[..., None] * e[None]         # (N, E, D)
    d2 = np.sum((q[:, None, :] - c) ** 2, axis=-1)
    j = np.argmin(d2, axis=1)
    rows = np.arange(len(q))
    return c[rows, j], np.sqrt(d2[rows, j]), j


def _right_normal(e: np.ndarray) -> np.ndarray:
    """Return the unit vectors of e (..., 2) turned a quarter to the right."""
    n = np.stack([e[..., 1], -e[..., 0]], axis=-1)
    return _unit(n, np.linalg.norm(n, axis=-1))


def winding_number(q: np.ndarray, vertices: Any) -> np.ndarray:
    """Return the winding number (N,) of the closed polygon `vertices` (V, 2) around each q (N, 2)."""
    v = np.asarray(vertices, dtype=float)
    a, b = v, np.roll(v, -1, axis=0)
    qx, qy = q[:, None, 0], q[:, None, 1]
    left = (b[:, 0] - a[:, 0]) * (qy - a[:, 1]) - (qx - a[:, 0]) * (b[:, 1] - a[:, 1])   # (N, V)
    up = (a[:, 1] <= qy) & (b[:, 1] > qy) & (left > 0)
    down = (a[:, 1] > qy) & (b[:, 1] <= qy) & (left < 0)
    return np.sum(up, axis=1) - np.sum(down, axis=1)


def closest(q: np.ndarray, ob: Mapping[str, Any]) -> tuple[np.ndarray, np.ndarray]:
    """Return (delta (N,), n_hat (N, D)): the signed distance from each q (N, D) to the surface of
    obstacle ob (m, negative inside) and the outward unit normal at the closest surface point, which is
    q - delta n_hat. n_hat is 0 at a disc's centre and on a pillar's axis inside it.

    disc/sphere: |q - o| - R. box: the distance to the box outside; inside, minus the distance to the
    nearest face (ties: lowest axis, lower face first). polygon: the distance to its nearest edge, negative
    where the winding number is not 0; on an edge, n_hat is the edge's outward normal. wall: the distance
    to its segment chain minus half the thickness; on the chain, n_hat is the left of the segment. pillar:
    a finite or infinite vertical cylinder. seabed: z + depth, n_hat = +z. surface: -depth - z, n_hat = -z.
    """
    q = np.asarray(q, dtype=float)
    n, dim = q.shape
    kind = ob.get("type", "disc")
    if kind == "disc":
        z = q - np.asarray(ob["centre"], dtype=float)
        d = np.linalg.norm(z, axis=-1)
        return d - float(ob["radius"]), _unit(z, d)
    if kind == "seabed":
        return q[:, 2] + float(ob["depth"]), _axis(dim, 2, np.ones(n))
    if kind == "surface":
        return -float(ob.get("depth", 0.0)) - q[:, 2], _axis(dim, 2, -np.ones(n))
    if kind == "box":
        lo, hi = np.asarray(ob["min"], dtype=float), np.asarray(ob["max"], dtype=float)
        excess = np.where(q < lo, q - lo, np.where(q > hi, q - hi, 0.0))
        outside = np.any((q < lo) | (q > hi), axis=1)
        d_out = np.linalg.norm(excess, axis=-1)
        gaps = np.stack([q - lo, hi - q], axis=-1).reshape(n, 2 * dim)   # lo0, hi0, lo1, hi1, ...
        j = np.argmin(gaps, axis=1)
        inward = np.zeros((n, dim))
        inward[np.arange(n), j // 2] = np.where(j % 2 == 0, -1.0, 1.0)
        delta = np.where(outside, d_out, -gaps[np.arange(n), j])
        return delta, np.where(outside[:, None], _unit(excess, d_out), inward)
    if kind in ("polygon", "wall"):
        key = "vertices" if kind == "polygon" else "points"
        v = np.asarray(ob[key], dtype=float)
        a, b = (v, np.roll(v, -1, axis=0)) if kind == "polygon" else (v[:-1], v[1:])
        c, d, j = _segments(q, a, b)
        edge = _right_normal(b - a)[j]                     # outward for a counter-clockwise polygon
        if kind == "wall":
            normal = np.where((d > 0)[:, None], _unit(q - c, d), -edge)
            return d - 0.5 * float(ob["thickness"]), normal
        area2 = np.sum(a[:, 0] * b[:, 1] - b[:, 0] * a[:, 1])
        sign = np.where(winding_number(q, v) != 0, -1.0, 1.0)
        normal = np.where((d > 0)[:, None], sign[:, None] * _unit(q - c, d), np.sign(area2) * edge)
        return sign * d, normal
    if kind == "pillar":
        radial = q.copy()
        radial[:, :2] -= np.asarray(ob["centre"], dtype=float)
        radial[:, 2] = 0.0
        r = np.linalg.norm(radial, axis=-1)
        out = _unit(radial, r)
        d_r = r - float(ob["radius"])
        z_lo = ob.get("z_min") if ob.get("z_min") is not None else -np.inf
        z_hi = ob.get("z_max") if ob.get("z_max") is not None else np.inf
        top, bottom = q[:, 2] - z_hi, z_lo - q[:, 2]
        d_z = np.where(top > bottom, top, bottom)
        cap = _axis(dim, 2, np.where(top > bottom, 1.0, -1.0))
        corner = (d_r > 0) & (d_z > 0)
        d_zc = np.where(corner, d_z, 0.0)                  # finite where it is used
        d_rc = np.where(corner, d_r, 0.0)
        rim = np.hypot(d_rc, d_zc)
        side = d_r >= d_z
        delta = np.where(corner, rim, np.where(side, d_r, d_z))
        normal = np.where(corner[:, None], _unit(out * d_rc[:, None] + cap * d_zc[:, None], rim),
                          np.where(side[:, None], out, cap))
        return delta, normal
    raise ValueError(f"unsupported obstacle type {kind!r}")


def _pillar_side(q: np.ndarray, ob: Mapping[str, Any]) -> np.ndarray:
    """Return where (N,) a pillar's closest surface point is on its side: q within its z range and
    nearer the side than a cap (False for every other shape)."""
    if ob.get("type") != "pillar":
        return np.zeros(len(q), dtype=bool)
    z_lo = ob.get("z_min") if ob.get("z_min") is not None else -np.inf
    z_hi = ob.get("z_max") if ob.get("z_max") is not None else np.inf
    d_z = np.maximum(q[:, 2] - z_hi, z_lo - q[:, 2])
    d_r = np.linalg.norm(q[:, :2] - np.asarray(ob["centre"], dtype=float), axis=-1) - float(ob["radius"])
    return (d_z <= 0) & (d_r >= d_z)


def _obstacle_geometry(q: np.ndarray, obstacles: Obstacles):
    """Return rho (N, M) in m, a_hat (N, M, D) and R_ref (M,) (§1, docs/obstacles.md).

    rho = max(0, R_ref + delta) and a_hat = n_hat; for a disc rho = |q_i - o_k| and
    a_hat = (q_i - o_k)/rho (0 at a centre), and on a pillar's side the same in x-y.
    """
    q = np.asarray(q, dtype=float)
    n, dim = q.shape
    rho, a_hat = np.zeros((n, len(obstacles))), np.zeros((n, len(obstacles), dim))
    r_ref = np.array([reference_radius(ob) for ob in obstacles], dtype=float)
    for k, ob in enumerate(obstacles):
        delta, normal = closest(q, ob)
        rho[:, k], a_hat[:, k] = np.maximum(0.0, r_ref[k] + delta), normal
        if ob.get("type", "disc") == "disc":
            away = q - np.asarray(ob["centre"], dtype=float)
            rho[:, k] = np.linalg.norm(away, axis=-1)
            a_hat[:, k] = _unit(away, rho[:, k])
        side = _pillar_side(q, ob)
        if side.any():
            radial = q.copy()
            radial[:, :2] -= np.asarray(ob["centre"], dtype=float)
            radial[:, 2] = 0.0
            r = np.linalg.norm(radial, axis=-1)
            rho[side, k], a_hat[side, k] = r[side], _unit(radial, r)[side]
    return rho, a_hat, r_ref


def _obstacle_velocities(obstacles: Obstacles, dim: int) -> np.ndarray:
    """Return each obstacle's current velocity (M, D) in m/s ("velocity", 0 if absent)."""
    return np.array([ob.get("velocity") or [0.0] * dim for ob in obstacles], dtype=float).reshape(-1, dim)


def repulsion_length(radius: Any, term: Term) -> Any:
    """Return L_o,k (§3.2): term["l_o"] if given, else R_k / s_p with s_p = ((n-1)/(gamma n))^(1/n), in m.

    This choice puts the force peak on the obstacle surface. For n = 2, gamma = 2, L_o = 2 R.
    """
    if term.get("l_o") is not None:
        return _scalar(np.full(np.shape(radius), float(term["l_o"])))
    n, gamma = term["n"], term["gamma"]
    s_p = ((n - 1.0) / (gamma * n)) ** (1.0 / n)
    return _scalar(np.asarray(radius, dtype=float) / s_p)


def repulsion_magnitude(rho: Any, radius: Any, term: Term) -> Any:
    """Compute the repulsion magnitude of §3.2 (paper Eq. 24, corrected), in m/s^2.

    f_rep(rho_k) = lambda alpha_o gamma n rho^(n-1) L^-n exp(-gamma (rho/L)^n).

    The force is f_rep a_hat. f_rep(0) = 0 for n > 1.
    """
    lam, alpha_o, gamma, n = term["lambda"], term["alpha_o"], term["gamma"], term["n"]
    rho = np.asarray(rho, dtype=float)
    big_l = np.asarray(repulsion_length(radius, term), dtype=float)
    return _scalar(lam * alpha_o * gamma * n * rho ** (n - 1.0) * big_l ** (-n)
                   * np.exp(-gamma * (rho / big_l) ** n))


def repulsion_potential(rho: Any, radius: Any, term: Term) -> Any:
    """Compute U_rep(rho_k) = lambda alpha_o exp(-gamma (rho/L)^n) (§3.2), in m^2/s^2.

    It equals lambda alpha_o at the centre.
    """
    rho = np.asarray(rho, dtype=float)
    big_l = np.asarray(repulsion_length(radius, term), dtype=float)
    return _scalar(term["lambda"] * term["alpha_o"] * np.exp(-term["gamma"] * (rho / big_l) ** term["n"]))


NEGLIGIBLE = 1e-16   # Shoal's cut-off of the exponential obstacle terms


def exponential_reach(radius: Any, term: Term) -> Any:
    """Distance from the centre (m) beyond which an exponential obstacle term's weight relative to the
    surface is below NEGLIGIBLE: L (x_R - ln(NEGLIGIBLE)/gamma)^(1/n), with x_R = (R/L)^n."""
    big_l = np.asarray(repulsion_length(radius, term), dtype=float)
    x_r = (np.asarray(radius, dtype=float) / big_l) ** term["n"]
    return _scalar(big_l * (x_r - math.log(NEGLIGIBLE) / term["gamma"]) ** (1.0 / term["n"]))


def within_exponential_reach(rho: np.ndarray, radii: np.ndarray, term: Term) -> np.ndarray:
    """Where an exponential obstacle term acts: its weight exp(-gamma[(rho/L)^n - (R/L)^n]) relative to
    the surface is at least NEGLIGIBLE (beyond, the contribution is below double-precision resolution of
    the surface force, and Shoal drops it). rho (N, M), radii (M,) -> bool (N, M)."""
    gamma, n = term["gamma"], term["n"]
    big_l = np.asarray(repulsion_length(radii, term), dtype=float)[None, :]
    return gamma * ((rho / big_l) ** n - (radii[None, :] / big_l) ** n) <= -math.log(NEGLIGIBLE)


def exponential_repulsion(q: np.ndarray, obstacles: Obstacles, term: Term) -> np.ndarray:
    """Compute sum_k F_rep,k = sum_k f_rep(rho_k) a_hat_k (§3.2). q: (N, D) -> (N, D), m/s^2.

    The force is 0 at an obstacle centre and dropped where it is negligible (within_exponential_reach).
    """
    rho, a_hat, radii = _obstacle_geometry(q, obstacles)
    f = np.asarray(repulsion_magnitude(rho, radii[None, :], term))
    f = np.where(within_exponential_reach(rho, radii, term), f, 0.0)
    return np.sum(f[..., None] * a_hat, axis=1)


def exponential_repulsion_potential(q: np.ndarray, obstacles: Obstacles, term: Term) -> np.ndarray:
    """Compute sum_k U_rep,k(q_i) for each agent (§3.2). Returns (N,) in m^2/s^2."""
    rho, _, radii = _obstacle_geometry(q, obstacles)
    return np.sum(np.asarray(repulsion_potential(rho, radii[None, :], term)), axis=1)


def velocity_repulsion(q: np.ndarray, p: np.ndarray, obstacles: Obstacles, term: Term) -> np.ndarray:
    """Compute sum_k F_v,k (§3.2, the "F_rep generated by AUV speed"). q, p: (N, D). Returns (N, D).

    F_v,k = k_v w_k max(0, -(p_i - v_k) . a_hat_k) a_hat_k, with
    w_k = min(1, exp(-gamma [(rho_k/L)^n - (R_k/L)^n])) and v_k the obstacle's velocity (0 if fixed).
    The term is dissipative: it only cancels velocity directed toward the obstacle. It is 0 at a centre,
    where a_hat = 0.
    """
    rho, a_hat, radii = _obstacle_geometry(q, obstacles)
    gamma, n = term["gamma"], term["n"]
    big_l = np.asarray(repulsion_length(radii, term), dtype=float)[None, :]
    w = np.minimum(1.0, np.exp(-gamma * ((rho / big_l) ** n - (radii[None, :] / big_l) ** n)))
    w = np.where(within_exponential_reach(rho, radii, term), w, 0.0)
    p_rel = np.asarray(p, dtype=float)[:, None, :] - _obstacle_velocities(obstacles, a_hat.shape[-1])[None]
    approach = np.maximum(0.0, -np.einsum("nmd,nmd->nm", a_hat, p_rel))
    return np.sum((term["k_v"] * w * approach)[..., None] * a_hat, axis=1)


# ---------------------------------------------------------------------------
# 3.4  Classic repulsions: (K) Khatib, (S) paper-literal Eq. 17, (G) Ge-Cui
# ---------------------------------------------------------------------------
# rho is the distance to the obstacle centre. These fields are singular at rho = 0, an obstacle
# centre, where the model defines no value (U -> infinity). Evaluating them there gives inf/nan
# with a NumPy RuntimeWarning. At the goal (rho_g = 0) they are finite.

def khatib_repulsion(q: np.ndarray, obstacles: Obstacles, term: Term) -> np.ndarray:
    """Compute (K) F = eta (1/rho - 1/rho0) rho^-2 a_hat for rho <= rho0, else 0 (§3.4). (N, D).

    The force is summed over obstacles.
    """
    rho, a_hat, _ = _obstacle_geometry(q, obstacles)
    eta, rho0 = term["eta"], term["rho0"]
    mag = np.where(rho <= rho0, eta * (1.0 / rho - 1.0 / rho0) / rho ** 2, 0.0)
    return np.sum(mag[..., None] * a_hat, axis=1)


def khatib_potential(q: np.ndarray, obstacles: Obstacles, term: Term) -> np.ndarray:
    """Compute (K) U = 1/2 eta (1/rho - 1/rho0)^2 for rho <= rho0, else 0 (§3.4), summed. Returns (N,)."""
    rho, _, _ = _obstacle_geometry(q, obstacles)
    eta, rho0 = term["eta"], term["rho0"]
    return np.sum(np.where(rho <= rho0, 0.5 * eta * (1.0 / rho - 1.0 / rho0) ** 2, 0.0), axis=1)


def paper_literal_repulsion(q: np.ndarray, obstacles: Obstacles, target_position: Any,
                            term: Term) -> np.ndarray:
    """Compute (S) the paper-literal Eq. 17 with rho0 := rho_g (§3.4). Returns (N, D).

    F = eta (1/rho - 1/rho_g)(a_hat/rho^2 + n_RG/rho_g^2) for rho < rho_g, else 0.
    """
    rho, a_hat, _ = _obstacle_geometry(q, obstacles)
    rho_g, n_rg = _goal_geometry(q, target_position)
    inside = rho < rho_g[:, None]                  # empty when the AUV is at the goal (rho_g = 0)
    inv_g = _inverse(rho_g)[:, None]               # 1/rho_g, only used where inside
    k = np.where(inside, term["eta"] * (1.0 / rho - inv_g), 0.0)[..., None]
    return np.sum(k * (a_hat / rho[..., None] ** 2 + (n_rg * inv_g ** 2)[:, None, :]), axis=1)


def paper_literal_potential(q: np.ndarray, obstacles: Obstacles, target_position: Any,
                            term: Term) -> np.ndarray:
    """Compute (S) U = 1/2 eta (1/rho - 1/rho_g)^2 for rho < rho_g, else 0 (§3.4). Returns (N,)."""
    rho, _, _ = _obstacle_geometry(q, obstacles)
    rho_g = _goal_geometry(q, target_position)[0]
    inv_g = _inverse(rho_g)[:, None]
    return np.sum(np.where(rho < rho_g[:, None], 0.5 * term["eta"] * (1.0 / rho - inv_g) ** 2, 0.0), axis=1)


def ge_cui_repulsion(q: np.ndarray, obstacles: Obstacles, target_position: Any, term: Term) -> np.ndarray:
    """Compute (G) the Ge-Cui repulsion for rho <= rho0 (§3.4). Returns (N, D).

    F = eta (1/rho - 1/rho0)(rho_g^kappa / rho^2) a_hat
        + (kappa/2) eta (1/rho - 1/rho0)^2 rho_g^(kappa-1) n_RG.
    """
    rho, a_hat, _ = _obstacle_geometry(q, obstacles)
    rho_g, n_rg = _goal_geometry(q, target_position)
    rho_g = rho_g[:, None]
    eta, rho0, kappa = term["eta"], term["rho0"], term["kappa"]
    inside = (rho <= rho0)[..., None]
    x = (1.0 / rho - 1.0 / rho0)[..., None]
    radial = eta * x * (rho_g ** kappa / rho ** 2)[..., None] * a_hat
    goalward = 0.5 * kappa * eta * x ** 2 * (rho_g ** (kappa - 1.0))[..., None] * n_rg[:, None, :]
    return np.sum(np.where(inside, radial + goalward, 0.0), axis=1)


def ge_cui_potential(q: np.ndarray, obstacles: Obstacles, target_position: Any, term: Term) -> np.ndarray:
    """Compute (G) U = 1/2 eta (1/rho - 1/rho0)^2 rho_g^kappa for rho <= rho0, else 0 (§3.4). (N,)."""
    rho, _, _ = _obstacle_geometry(q, obstacles)
    rho_g = _goal_geometry(q, target_position)[0][:, None]
    eta, rho0, kappa = term["eta"], term["rho0"], term["kappa"]
    u = 0.5 * eta * (1.0 / rho - 1.0 / rho0) ** 2 * rho_g ** kappa
    return np.sum(np.where(rho <= rho0, u, 0.0), axis=1)


# ---------------------------------------------------------------------------
# 3.4  Olfati-Saber beta-agents
# ---------------------------------------------------------------------------

def beta_agents(q: np.ndarray, p: np.ndarray, obstacles: Obstacles, term: Term) -> np.ndarray:
    """Compute the beta-agent obstacle term of §3.4 (Olfati-Saber, disc obstacles). q, p: (N, D) -> (N, D).

    For each obstacle: P = I - a_hat a_hat^T, q_hat the closest surface point and
    p_hat = v_k + mu P (p_i - v_k), v_k the obstacle's velocity (0 if fixed). On a disc, a sphere or a
    pillar's side mu = R/rho and q_hat = mu q_i + (1-mu) o_k (o_k the centre, or the axis point at q_i's
    height); on every other surface mu = 1 and q_hat = q_i - delta n_hat. Then
    u = c1b sum phi_beta(||q_hat - q_i||_sigma) n_hat + c2b sum b_k (p_hat - p_i), summed over
    the k with rho > 0 and ||q_hat - q_i|| < r', where n_hat = sigma_eps(q_hat - q_i),
    b_k = rho_h(||q_hat - q_i||_sigma / d_beta) and d_beta = ||d'||_sigma.
    """
    q = np.asarray(q, dtype=float)
    p = np.asarray(p, dtype=float)
    eps, h = term["epsilon"], term["h"]
    d_beta = float(sigma_norm_scalar(term["d_prime"], eps))
    rho, a_hat, radii = _obstacle_geometry(q, obstacles)
    n, dim = q.shape
    mu = np.ones_like(rho)
    q_hat = np.zeros_like(a_hat)
    for k, ob in enumerate(obstacles):
        delta, normal = closest(q, ob)
        q_hat[:, k] = q - delta[:, None] * normal                          # flat faces: mu = 1
        curved = np.full(n, ob.get("type", "disc") == "disc") | _pillar_side(q, ob)
        if curved.any():
            centre = np.zeros((n, dim))
            centre[:, :len(ob["centre"])] = ob["centre"]
            if ob.get("type") == "pillar":
                centre[:, 2] = q[:, 2]
            m = radii[k] * _inverse(rho[:, k])
            curved_hat = m[:, None] * q + (1.0 - m[:, None]) * centre
            if ob.get("type") == "pillar":
                curved_hat[:, 2] = q[:, 2]
            mu[curved, k] = m[curved]
            q_hat[curved, k] = curved_hat[curved]
    v = _obstacle_velocities(obstacles, dim)[None]                          # (1, M, D)
    p_rel = p[:, None, :] - v
    p_along = np.einsum("nmd,nmd->nm", a_hat, p_rel)[..., None] * a_hat      # (a a^T)(p - v)
    p_hat = v + mu[..., None] * (p_rel - p_along)                           # v + mu P (p - v)
    diff = q_hat - q[:, None, :]                                            # (N, M, D)
    active = (np.linalg.norm(diff, axis=-1) < term["r_prime"]) & (rho > 0)
    z = np.asarray(sigma_norm(diff, eps))
    grad_w = np.where(active, np.asarray(phi_beta(z, d_beta, h)), 0.0)[..., None]
    cons_w = np.where(active, np.asarray(bump(z / d_beta, h)), 0.0)[..., None]
    gradient_part = np.sum(grad_w * sigma_grad(diff, eps), axis=1)
    consensus_part = np.sum(cons_w * (p_hat - p[:, None, :]), axis=1)
    return term["c1_beta"] * gradient_part + term["c2_beta"] * consensus_part


# ---------------------------------------------------------------------------
# 3.5  Vasarhelyi's flocking law (docs/methods.md)
# ---------------------------------------------------------------------------

def braking_curve(r: Any, a: float, p: float) -> Any:
    """D(r, a, p) (m/s): 0 for r <= 0, r p for 0 < r p < a/p, sqrt(2 a r - a^2/p^2) beyond."""
    r = np.asarray(r, dtype=float)
    far = np.sqrt(np.maximum(2.0 * a * r - a * a / (p * p), 0.0))
    return _scalar(np.where(r <= 0.0, 0.0, np.where(r * p < a / p, r * p, far)))


def _braking_distance(v: float, a: float, p: float) -> float:
    """r (m) with D(r, a, p) = v (m/s)."""
    return v / p if v < a / p else (v * v + a * a / (p * p)) / (2.0 * a)


def _vasarhelyi_pairs(q: np.ndarray, term: Term) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(q_i - q_j (N, N, D), r_ij (N, N), neighbour mask (N, N): 0 < r_ij < neighbour_distance)."""
    away = q[:, None, :] - q[None, :, :]
    r = np.linalg.norm(away, axis=-1)
    return away, r, (r > 0.0) & (r < term["neighbour_distance"])


def vasarhelyi_repulsion(q: np.ndarray, term: Term) -> np.ndarray:
    """sum_j p_rep (r0_rep - r_ij) (q_i - q_j)/r_ij over neighbours with r_ij < r0_rep. (N, D), m/s."""
    away, r, near = _vasarhelyi_pairs(q, term)
    w = np.where(near & (r < term["r0_rep"]), term["p_rep"] * (term["r0_rep"] - r) * _inverse(r), 0.0)
    return np.sum(w[..., None] * away, axis=1)


def vasarhelyi_friction(q: np.ndarray, p: np.ndarray, term: Term) -> np.ndarray:
    """sum_j -C_frict (|v_ij| - v_max_ij) v_ij/|v_ij| where |v_ij| > v_max_ij, v_ij = p_i - p_j and
    v_max_ij = max(v_frict, D(r_ij - r0_frict, a_frict, p_frict)). (N, D), m/s."""
    _, r, near = _vasarhelyi_pairs(q, term)
    v = p[:, None, :] - p[None, :, :]
    speed = np.linalg.norm(v, axis=-1)
    allowed = np.maximum(term["v_frict"], braking_curve(r - term["r0_frict"], term["a_frict"], term["p_frict"]))
    w = np.where(near & (speed > allowed), -term["c_frict"] * (speed - allowed) * _inverse(speed), 0.0)
    return np.sum(w[..., None] * v, axis=1)


def vasarhelyi_shill(q: np.ndarray, p: np.ndarray, obstacles: Obstacles, term: Term) -> np.ndarray:
    """sum_s -(|v_is| - v_smax) v_is/|v_is| where |v_is| > v_smax: a shill agent per obstacle at its surface point
    nearest q_i (distance delta), moving at v_shill along the outward normal plus the obstacle's velocity;
    v_is = p_i - v_s, v_smax = D(delta - r0_shill, a_shill, p_shill); shills farther than
    r0_shill + D^-1(v_shill + v_max) are not looked at. (N, D), m/s."""
    q = np.asarray(q, dtype=float)
    u = np.zeros_like(q)
    reach = term["r0_shill"] + _braking_distance(term["v_shill"] + term["v_max"], term["a_shill"], term["p_shill"])
    for ob, velocity in zip(obstacles, _obstacle_velocities(obstacles, q.shape[-1])):
        delta, normal = closest(q, ob)
        v = p - (term["v_shill"] * normal + velocity)
        speed = np.linalg.norm(v, axis=-1)
        allowed = braking_curve(delta - term["r0_shill"], term["a_shill"], term["p_shill"])
        w = np.where((delta <= reach) & (speed > allowed), -(speed - allowed) * _inverse(speed), 0.0)
        u = u + w[:, None] * v
    return u


def vasarhelyi_target(q: np.ndarray, goal: Any, term: Term) -> np.ndarray:
    """min(v_flock, D(rho_g, a_frict, p_frict)) toward the goal (N, D), m/s (goal: the settled goals, or the target)."""
    to = np.broadcast_to(np.asarray(goal, dtype=float), q.shape) - q
    rho = np.linalg.norm(to, axis=-1)
    speed = np.minimum(term["v_flock"], braking_curve(rho, term["a_frict"], term["p_frict"]))
    return _unit(to, rho) * speed[:, None]


def vasarhelyi(q: np.ndarray, p: np.ndarray, obstacles: Obstacles, goal: Any, term: Term) -> np.ndarray:
    """u = (v_d - p)/tau, v_d the sum of the four terms with its length capped at v_max. (N, D), m/s^2."""
    q = np.asarray(q, dtype=float)
    p = np.asarray(p, dtype=float)
    desired = (vasarhelyi_target(q, goal, term) + vasarhelyi_repulsion(q, term)
               + vasarhelyi_friction(q, p, term) + vasarhelyi_shill(q, p, obstacles, term))
    speed = np.linalg.norm(desired, axis=-1)
    scale = np.where(speed > term["v_max"], term["v_max"] * _inverse(speed), 1.0)
    return (desired * scale[:, None] - p) / term["time_constant"]


# ---------------------------------------------------------------------------
# 3    The control law and 2  the integrator
# ---------------------------------------------------------------------------

def _term_control(q: np.ndarray, p: np.ndarray, spec: Mapping[str, Any], term: Term,
                  obstacles: Obstacles, goals: np.ndarray | None = None, t: float = 0.0) -> np.ndarray:
    """Compute one term's contribution to u, dispatching on term["type"] (the world description). (N, D).

    `obstacles` are where they are at the time of evaluation t (s, obstacles_at)."""
    kind = term["type"]
    goal = spec.get("target", {}).get("position") if goals is None else goals
    if kind == "formation":
        return formation(q, p, term)
    if kind == "exponential_attraction":
        return exponential_attraction(q, goal, term)
    if kind == "classic_attraction":
        return classic_attraction(q, goal, term)
    if kind == "gamma_agent":
        return gamma_agent(q, p, goal, term)
    if kind == "damping":  # over the ground: the velocity through the water plus the current
        drift = current_velocity(q, spec.get("current"), t)
        return damping(p if drift is None else p + drift, term)
    if kind == "exponential_repulsion":
        return exponential_repulsion(q, obstacles, term)
    if kind == "velocity_repulsion":
        return velocity_repulsion(q, p, obstacles, term)
    if kind == "khatib_repulsion":
        return khatib_repulsion(q, obstacles, term)
    if kind == "paper_literal_repulsion":
        return paper_literal_repulsion(q, obstacles, goal, term)
    if kind == "ge_cui_repulsion":
        return ge_cui_repulsion(q, obstacles, goal, term)
    if kind == "beta_agents":
        return beta_agents(q, p, obstacles, term)
    if kind == "vasarhelyi":
        return vasarhelyi(q, p, obstacles, goal, term)
    raise ValueError(f"unknown term type {kind!r}")


def settled_goals(q: np.ndarray, target: Mapping[str, Any], goals: np.ndarray | None) -> np.ndarray | None:
    """The points (N, D), m, the target terms pull toward, with the target's settling region
    (``settle_radius`` S, m): an agent whose goal is the target g is pulled to the nearest point of the
    disc (ball) of radius S around g, g + S·(q_i − g)/|q_i − g|, and not at all inside it (its goal is
    where it is). Other goals (an escape's sub-goals) have no region. None: the target, no region."""
    radius = target.get("settle_radius", 0.0)
    if not radius:
        return goals
    g = np.asarray(target["position"], dtype=float)
    aimed = np.broadcast_to(g, q.shape) if goals is None else np.asarray(goals, dtype=float)
    at_target = np.all(aimed == g, axis=-1)
    away = q - g
    d = np.linalg.norm(away, axis=-1)
    rim = g + away * (radius / np.where(d > 0, d, 1.0))[:, None]
    settled = np.where((d <= radius)[:, None], q, rim)
    return np.where(at_target[:, None], settled, aimed)


def control(q: np.ndarray, p: np.ndarray, spec: Mapping[str, Any], t: float = 0.0,
            goals: np.ndarray | None = None, known: list[dict[int, tuple]] | None = None) -> np.ndarray:
    """Compute u_i as the sum of spec["terms"] in list order (§3, Eq. 1), with the obstacles where they
    are at time t (s). Returns (N, D), m/s^2. goals (N, D), if given, replaces the target per agent
    (an escape's sub-goals, see escape_update). known, if given (acoustic links, see acoustic_update),
    holds per agent i the last states received {j: (q_j, p_j, step sent)}: the formation term of i then
    uses its own true state and those states, in increasing j, instead of the true ones.

    Eq. 1 reads u = u^alpha + u^o + u^gamma.
    """
    q = np.asarray(q, dtype=float)
    p = np.asarray(p, dtype=float)
    obstacles = obstacles_at(spec.get("obstacles", []), t, q.shape[-1])
    goals = settled_goals(q, spec.get("target", {}), goals)
    u = np.zeros_like(q)
    for term in spec.get("terms", []):
        if known is not None and term["type"] == "formation":
            u = u + np.array([_formation_known(q[i], p[i], known[i], term) for i in range(len(q))]).reshape(q.shape)
        else:
            u = u + _term_control(q, p, spec, term, obstacles, goals, t)
    return u


def _formation_known(qi: np.ndarray, pi: np.ndarray, known: dict[int, tuple], term: Term) -> np.ndarray:
    """The formation control of one agent from its own state and the neighbour states it knows."""
    js = sorted(known)
    q = np.array([qi] + [known[j][0] for j in js], dtype=float)
    p = np.array([pi] + [known[j][1] for j in js], dtype=float)
    return formation(q, p, term)[0]


_MASK64 = (1 << 64) - 1


def splitmix64(x: int) -> int:
    """splitmix64's output function of state x (integers masked to 64 bits), as the engine's."""
    z = (x + 0x9E3779B97F4A7C15) & _MASK64
    z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & _MASK64
    z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & _MASK64
    return z ^ (z >> 31)


def acoustic_uniform(seed: int, step: int, i: int, j: int, c: int) -> float:
    """A uniform number in [0, 1) for (seed, step, i, j, c): h = seed; h = splitmix64(h ^ v) for v in order."""
    h = seed & _MASK64
    for v in (step, i, j, c):
        h = splitmix64(h ^ v)
    return (h >> 11) * 2.0**-53


def acoustic_normal(seed: int, step: int, i: int, j: int, d: int) -> float:
    """A standard normal number for (seed, step, i, j, coordinate d): Box-Muller from c = 1 + 2d, 2 + 2d."""
    u1 = 1.0 - acoustic_uniform(seed, step, i, j, 1 + 2 * d)
    u2 = acoustic_uniform(seed, step, i, j, 2 + 2 * d)
    return math.sqrt(-2.0 * math.log(u1)) * math.cos(2.0 * math.pi * u2)


def acoustic_state(n: int) -> dict[str, Any]:
    """The initial state of the acoustic links of n AUVs: nothing known, nothing in flight, no message."""
    return {"known": [{} for _ in range(n)], "in_flight": [], "sent": np.zeros(n, int),
            "received": np.zeros(n, int), "lost": np.zeros(n, int)}


def acoustic_update(state: dict[str, Any], k: int, q: np.ndarray, p: np.ndarray, spec: Mapping[str, Any]) -> None:
    """Step k of the acoustic links (docs/acoustic.md), in place on `state` (from acoustic_state).

    Every j sends (q_j, p_j) to every i != j with ||q_i - q_j|| < range; the message is lost when
    acoustic_uniform(seed, k, i, j, 0) < loss, else carries q_j + noise acoustic_normal(seed, k, i, j, d)
    per coordinate d and arrives at step k + L, L = round(latency / dt). Then each i forgets the j whose
    last message arrived more than timeout / dt steps ago (k - sent - L > timeout / dt; without a timeout:
    > 0, nothing arrived at this step).
    """
    a = spec["acoustic"]
    seed, loss, noise = int(a.get("seed", 0)), a.get("loss", 0.0), a.get("position_noise", 0.0)
    n, dim = q.shape
    latency = round(a.get("latency", 0.0) / spec["dt"])
    dist = np.linalg.norm(q[None, :, :] - q[:, None, :], axis=-1)
    batch = []
    for i in range(n):
        got = {}
        for j in range(n):
            if j == i or not dist[i, j] < a["range"]:
                continue
            state["sent"][j] += 1
            if loss > 0 and acoustic_uniform(seed, k, i, j, 0) < loss:
                state["lost"][i] += 1
                continue
            qj = q[j].copy()
            if noise > 0:
                for d in range(dim):
                    qj[d] += noise * acoustic_normal(seed, k, i, j, d)
            got[j] = (qj, p[j].copy(), k)
        batch.append(got)
    state["in_flight"].append(batch)
    if len(state["in_flight"]) > latency:
        for i, got in enumerate(state["in_flight"].pop(0)):
            state["received"][i] += len(got)
            state["known"][i].update(got)
    timeout = a.get("timeout")
    hold = 0.0 if timeout is None else timeout / spec["dt"]
    for known in state["known"]:
        for j in [j for j, (_, _, sent) in known.items() if float(k - sent - latency) > hold]:
            del known[j]


def escape_update(state: dict[str, np.ndarray], q: np.ndarray, p: np.ndarray, u: np.ndarray,
                  spec: Mapping[str, Any], t: float) -> None:
    """One step of stall detection and escape (docs/escape.md), in place on `state` (from escape_state).

    For each AUV in index order: while escaping, count the step and end the escape once ||q - s|| <= reach
    or escape_steps dt >= duration. Otherwise count consecutive steps with ||q - g|| > R_safe,
    ||p|| < v_stall and ||u|| < f_stall; when slow_steps dt first reaches tau, a stall is detected (once per stall);
    with strategy sub_goal the AUV then escapes toward s = q + L t_hat, t_hat the horizontal unit normal
    to g - q (left, (-y, x)) flipped to point away from the anchor of the obstacle of least clearance.
    """
    e = spec["escape"]
    dt = float(spec["dt"])
    dim = q.shape[1]
    g = np.asarray(spec["target"]["position"], dtype=float)
    obstacles = obstacles_at(spec.get("obstacles", []), t, dim)
    for i in range(len(q)):
        if state["escaping"][i]:
            state["escape_steps"][i] += 1
            if np.linalg.norm(q[i] - state["goals"][i]) <= e["reach"] or state["escape_steps"][i] * dt >= e["duration"]:
                state["escaping"][i] = False
                state["goals"][i] = g
            continue
        slow = (np.linalg.norm(q[i] - g) > spec["target"]["safe_radius"] and np.linalg.norm(p[i]) < e["v_stall"]
                and np.linalg.norm(u[i]) < e["f_stall"])
        state["slow_steps"][i] = state["slow_steps"][i] + 1 if slow else 0
        if state["slow_steps"][i] * dt < e["tau"] or (state["slow_steps"][i] - 1) * dt >= e["tau"]:
            continue  # a stall counts once, at the step its duration first reaches tau
        state["stalls"][i] += 1
        if e.get("strategy", "sub_goal") == "none":
            continue
        state["slow_steps"][i] = 0
        to_goal = g - q[i]
        horizontal = math.hypot(to_goal[0], to_goal[1])
        side = np.zeros(dim)
        if horizontal > 0:
            side[0], side[1] = -to_goal[1] / horizontal, to_goal[0] / horizontal
        else:
            side[0] = 1.0
        if obstacles:
            clear = [float(closest(q[i:i + 1], ob)[0][0]) for ob in obstacles]
            anchor = obstacle_anchor(obstacles[int(np.argmin(clear))], dim)
            away = q[i] - anchor
            if side[0] * away[0] + side[1] * away[1] < 0:
                side = -side
        state["goals"][i] = q[i] + e["distance"] * side
        state["escaping"][i] = True
        state["escape_steps"][i] = 0
        state["escapes"][i] += 1


def escape_state(n: int, spec: Mapping[str, Any]) -> dict[str, np.ndarray]:
    """The initial escape state of n AUVs: every goal the target, no stall, no escape."""
    g = np.asarray(spec["target"]["position"], dtype=float)
    return {"goals": np.tile(g, (n, 1)), "escaping": np.zeros(n, bool), "slow_steps": np.zeros(n, int),
            "escape_steps": np.zeros(n, int), "stalls": np.zeros(n, int), "escapes": np.zeros(n, int)}


def _shorten(v: np.ndarray, limit: float | None) -> np.ndarray:
    """Rows of v (N, D) longer than limit shortened to it, their direction kept."""
    if limit is None:
        return v
    norm = np.linalg.norm(v, axis=-1, keepdims=True)
    return np.where(norm > limit, limit * _unit(v, norm[..., 0]), v)


def _wrap(angle: np.ndarray) -> np.ndarray:
    """Angles (rad) in [-pi, pi)."""
    return angle - 2 * np.pi * np.floor((angle + np.pi) / (2 * np.pi))


def initial_headings(q: np.ndarray, p: np.ndarray, target_position: Any) -> np.ndarray:
    """Headings (N,) in rad of surge-yaw vehicles starting at q, p (N, D): along the horizontal velocity,
    or toward the target where that is zero."""
    toward = np.asarray(target_position, dtype=float) - q
    moving = np.hypot(p[:, 0], p[:, 1]) > 0
    return np.where(moving, np.arctan2(p[:, 1], p[:, 0]), np.arctan2(toward[:, 1], toward[:, 0]))


def vehicle_step(q: np.ndarray, p: np.ndarray, heading: np.ndarray, u: np.ndarray, dt: float,
                 vehicle: Mapping[str, Any], v_max: float | None = None):
    """One semi-implicit Euler step of the vehicle model (§2, docs/vehicles.md): returns (q, p, heading).

    double_integrator: p <- p + dt min(1, a_max/|u|) u; then p <- min(1, v_max/|p|) p; q <- q + dt p
    (v_max: vehicle["v_max"] or the world's).
    surge_yaw: aim a = p + dt u; turn toward a's horizontal direction at |psi'| <= turn_rate_max;
    surge s <- clip(s + clip(a . e_psi - s, +-a_max dt), 0, v_max) along the new heading e_psi; in 3-D
    the vertical speed w <- clip(w + clip(a_z - w, +-a_max dt), +-depth_rate_max); q <- q + dt p.
    """
    kind = vehicle.get("type", "double_integrator")
    if kind == "double_integrator":
        p = _shorten(p + dt * _shorten(u, vehicle.get("a_max")), vehicle.get("v_max", v_max))
        return q + dt * p, p, heading
    a_max, turn_max = vehicle["a_max"], vehicle["turn_rate_max"]
    aim = p + dt * u
    moving = (aim[:, 0] != 0) | (aim[:, 1] != 0)
    error = _wrap(np.arctan2(aim[:, 1], aim[:, 0]) - heading)
    turn = np.where(moving, np.clip(error / dt, -turn_max, turn_max), 0.0)
    heading = _wrap(heading + turn * dt)
    cos, sin = np.cos(heading), np.sin(heading)
    surge = np.hypot(p[:, 0], p[:, 1])
    wanted = aim[:, 0] * cos + aim[:, 1] * sin
    surge = np.clip(surge + np.clip(wanted - surge, -a_max * dt, a_max * dt), 0.0, vehicle["v_max"])
    p = p.copy()
    p[:, 0], p[:, 1] = surge * cos, surge * sin
    if p.shape[1] == 3:
        w = p[:, 2]
        limit = vehicle["depth_rate_max"]
        p[:, 2] = np.clip(w + np.clip(aim[:, 2] - w, -a_max * dt, a_max * dt), -limit, limit)
    return q + dt * p, p, heading


def _locate(axis: np.ndarray, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Cell index i (axis[i] <= x <= axis[i+1], x clamped to the axis' range) and weight toward axis[i+1]."""
    x = np.clip(x, axis[0], axis[-1])
    if len(axis) == 1:
        return np.zeros(np.shape(x), dtype=int), np.zeros(np.shape(x))
    i = np.clip(np.searchsorted(axis, x, side="right") - 1, 0, len(axis) - 2)
    return i, (x - axis[i]) / (axis[i + 1] - axis[i])


def gridded_velocity(q: np.ndarray, current: Mapping[str, Any], t: float) -> np.ndarray:
    """A gridded current at q (N, D) and time t (s): multilinear in space between the samples around q,
    linear in time; q and t clamped to the grid's range."""
    q = np.asarray(q, dtype=float)
    n, dim = q.shape
    axes = [np.asarray(a, dtype=float) for a in current["axes"]]
    times = np.asarray(current["times"], dtype=float)
    values = np.asarray(current["values"], dtype=float).reshape((len(times), *[len(a) for a in axes], dim))
    cells = [_locate(a, q[:, k]) for k, a in enumerate(axes)]
    k, s = _locate(times, np.array(t))

    def at(step):
        out = np.zeros((n, dim))
        for corner in itertools.product((0, 1), repeat=dim):
            weight = np.ones(n)
            index = [np.full(n, step)]
            for (i, w), up in zip(cells, corner):
                weight = weight * (w if up else 1.0 - w)
                index.append(i + up)
            out += weight[:, None] * values[tuple(index)]
        return out

    now = at(int(k))
    return now if s == 0.0 else (1.0 - s) * now + s * at(int(k) + 1)


def current_velocity(q: np.ndarray, current: Mapping[str, Any] | None, t: float = 0.0) -> np.ndarray | None:
    """The water velocity c(q, t) (N, D) in m/s of spec["current"] at positions q (N, D) in m and time t
    (s); None in still water (docs/currents.md).

    uniform: c = velocity. shear: c = velocity + gradient (q[axis] - origin).
    vortex (vertical axis through centre, r the horizontal distance to it, c = (v_theta/r) (-y, x, 0)):
    lamb_oseen v_theta = Gamma/(2 pi r) (1 - exp(-r^2/r_c^2)); rankine v_theta = Gamma r/(2 pi r_c^2) for
    r <= r_c, Gamma/(2 pi r) beyond; c = 0 on the axis. gridded: see gridded_velocity.
    """
    if current is None:
        return None
    if current["type"] == "gridded":
        return gridded_velocity(q, current, t)
    q = np.asarray(q, dtype=float)
    kind = current["type"]
    if kind == "uniform":
        return np.broadcast_to(np.asarray(current["velocity"], dtype=float), q.shape).copy()
    if kind == "shear":
        offset = q[:, current["axis"]] - current.get("origin", 0.0)
        return np.asarray(current["velocity"], dtype=float) + np.asarray(current["gradient"], dtype=float) * offset[:, None]
    if kind == "vortex":
        centre = np.asarray(current["centre"], dtype=float)
        x, y = q[:, 0] - centre[0], q[:, 1] - centre[1]
        r2 = x * x + y * y
        gamma, rc = current["circulation"], current["core_radius"]
        safe = np.where(r2 == 0.0, 1.0, r2)
        if current.get("profile", "lamb_oseen") == "lamb_oseen":
            omega = gamma / (2.0 * np.pi * safe) * (1.0 - np.exp(-safe / (rc * rc)))
        else:
            omega = np.where(safe <= rc * rc, gamma / (2.0 * np.pi * rc * rc), gamma / (2.0 * np.pi * safe))
        omega = np.where(r2 == 0.0, 0.0, omega)
        c = np.zeros_like(q)
        c[:, 0], c[:, 1] = -omega * y, omega * x
        return c
    raise ValueError(f"unknown current type {kind!r}")


def simulate(q0: np.ndarray, p0: np.ndarray, spec: Mapping[str, Any], steps: int,
             record_every: int = 1) -> dict[str, np.ndarray]:
    """Integrate the vehicles under the control law for `steps` steps (§2).

    Each step: u_k = u(q_k, p_k) with the obstacles at t_k = k dt; then (q, p) move by vehicle_step
    (remus_step for a "remus100") with spec["vehicle"] (default: the double integrator, p_{k+1} = p_k + dt u_k, then, if
    spec["v_max"] is set, p_{k+1} <- v_max p_{k+1}/||p_{k+1}|| where ||p_{k+1}|| > v_max, then
    q_{k+1} = q_k + dt p_{k+1}). With spec["current"], p is the velocity through the water and the
    step then adds the drift: q_{k+1} <- q_{k+1} + dt c(q_k). Frames are kept at steps 0, k, 2k, ... <= steps (k = record_every).
    Each frame holds q, p and u = u(q, p) at that frame's state.

    With spec["escape"], after u_k the stall detection and escape advance (escape_update) and the next
    controls use its goals. With spec["acoustic"], before u_k the links advance (acoustic_update) and
    the formation term uses the states each AUV last received.

    Returns a dict with "t" (T,) in s and "q", "p", "u" (T, N, D) (and, with spec["escape"], "stalls"
    and "escapes" (N,), the counts at the end).
    """
    if record_every < 1:
        raise ValueError("record_every must be >= 1")
    dt = float(spec["dt"])
    v_max = spec.get("v_max")
    vehicle = spec.get("vehicle") or {"type": "double_integrator"}
    q = np.array(q0, dtype=float)
    p = np.array(p0, dtype=float)
    heading = initial_headings(q, p, spec["target"]["position"]) if vehicle["type"] == "surge_yaw" else None
    body = remus_initial_state(q, p, spec["target"]["position"], vehicle) if vehicle["type"] == "remus100" else None
    frames = list(range(0, steps + 1, record_every))
    out = {key: np.empty((len(frames),) + q.shape) for key in ("q", "p", "u")}
    out["t"] = np.array(frames, dtype=float) * dt
    frame = 0
    escape = escape_state(len(q), spec) if spec.get("escape") else None
    acoustic = acoustic_state(len(q)) if spec.get("acoustic") else None
    for k in range(steps + 1):
        if acoustic is not None:
            acoustic_update(acoustic, k, q, p, spec)
        u = control(q, p, spec, k * dt, None if escape is None else escape["goals"],
                    None if acoustic is None else acoustic["known"])
        if escape is not None:
            escape_update(escape, q, p, u, spec, k * dt)
        if k % record_every == 0:
            out["q"][frame], out["p"][frame], out["u"][frame] = q, p, u
            frame += 1
        if k == steps:
            break
        drift = current_velocity(q, spec.get("current"), k * dt)
        if body is not None:
            q, p, body = remus_step(q, p, body, u, dt, vehicle)
        else:
            q, p, heading = vehicle_step(q, p, heading, u, dt, vehicle, v_max)
        if drift is not None:
            q = q + dt * drift
    if escape is not None:
        out["stalls"], out["escapes"] = escape["stalls"], escape["escapes"]
    if acoustic is not None:
        out["messages_sent"], out["messages_received"] = acoustic["sent"], acoustic["received"]
        out["messages_lost"] = acoustic["lost"]
    return out


# ---------------------------------------------------------------------------
# 4    Scenario and the reference parameter set R1
# ---------------------------------------------------------------------------

PAPER_OBSTACLE_CENTRES = ((80.0, 100.0), (100.0, 100.0), (120.0, 100.0),
                          (180.0, 200.0), (200.0, 150.0), (240.0, 200.0))   # m, paper
PAPER_VX0 = (16.509, 8.065, 13.032, 3.049, 6.798, 0.386, 15.366, 9.158, 0.871, 1.991)   # m/s, paper
PAPER_VY0 = (9.138, 12.176, 4.935, 8.590, 8.599, 0.980, 8.098, 9.565, 13.156, 14.539)   # m/s, paper
R1_DURATION = 250.0   # s [assumed]


def paper_initial_state() -> tuple[np.ndarray, np.ndarray]:
    """Return (q0, p0), each (10, 2), for §4 variant A.

    Positions are q_i = (10 + 7 (i mod 5), 10 + 7 floor(i/5)) m for i = 0..9, an [assumed] 5x2 grid
    at spacing d. Velocities are the paper's V_x0, V_y0 in m/s.
    """
    i = np.arange(10)
    q0 = np.stack([10.0 + 7.0 * (i % 5), 10.0 + 7.0 * (i // 5)], axis=1)
    p0 = np.stack([np.array(PAPER_VX0), np.array(PAPER_VY0)], axis=1)
    return q0, p0


def decelerate_b(p: np.ndarray) -> np.ndarray:
    """Return variant B (§4): each speed reduced by 0.8 m/s with the direction kept.

    p_i <- p_i max(0, ||p_i|| - 0.8)/||p_i||. Shape (N, D).
    """
    p = np.asarray(p, dtype=float)
    speed = np.linalg.norm(p, axis=-1)
    return np.maximum(0.0, speed - 0.8)[:, None] * _unit(p, speed)


def decelerate_c(p: np.ndarray) -> np.ndarray:
    """Return variant C (§4): p_i <- 0.8 p_i. Shape (N, D)."""
    return 0.8 * np.asarray(p, dtype=float)


def r1_spec(obstacle_radius: float = 5.0) -> dict[str, Any]:
    """Return the world spec for parameter set R1 (§4), using this project's own [assumed]/[tuned] values.

    The paper gives the obstacle centres, alpha_g = 5, beta = 0.5, m = 2, alpha_o = 1 and gamma = 2.
    Everything else is this project's choice, not the paper's: R = 5 m, goal (300, 300) m,
    R_safe = 20 m, dt = 0.02 s, no v_max, the alpha-term constants and gains, L_g = 150 m, n = 2,
    L_o = 2R, k_v = 4 1/s, lambda = 50 m^2/s^2 and the critical c2_gamma.
    """
    attraction = {"type": "exponential_attraction", "lambda": 50.0, "alpha_g": 5.0, "beta": 0.5,
                  "m": 2.0, "l_g": 150.0, "conic": True, "printed_sign": False}
    return {
        "dim": 2,
        "dt": 0.02,
        "v_max": None,
        "target": {"position": [300.0, 300.0], "safe_radius": 20.0},
        "obstacles": [{"type": "disc", "centre": list(c), "radius": obstacle_radius}
                      for c in PAPER_OBSTACLE_CENTRES],
        "terms": [
            {"type": "formation", "c1_alpha": 0.5, "c2_alpha": math.sqrt(2.0), "epsilon": 0.1,
             "d": 7.0, "r": 8.4, "h": 0.2, "a": 5.0, "b": 5.0},
            {"type": "exponential_repulsion", "lambda": 50.0, "alpha_o": 1.0, "gamma": 2.0,
             "n": 2.0, "l_o": None},
            {"type": "velocity_repulsion", "k_v": 4.0, "gamma": 2.0, "n": 2.0, "l_o": None},
            attraction,
            {"type": "damping", "c2_gamma": critical_damping(attraction)},
        ],
    }


# --- The REMUS 100 (docs/vehicles.md "remus100") --------------------------------------------------------
#
# Fossen's form M nu' + C_RB(nu) nu + C_A(nu) nu + D(nu) nu + g(eta) = tau with Prestero's coefficients,
# in Fossen's frame F = (x, -y, -z) of the world (a half turn about x: z down). A vehicle's parameters
# are the flat dict of docs/vehicles.md (every key of remus100.toml). Its state is a dict of arrays:
# "eta" (N, 6) = position in F and the Euler angles (phi, theta, psi); "nu" (N, 6) = (u, v, w, p, q, r)
# in the body; "act" (N, 3) = revolutions n (rpm), rudder and stern-plane angles (rad); "ref" (N, 4) =
# the reference speed, heading, depth and vertical speed (F); "integral" (N, 4) = the speed,
# heading, pitch and depth autopilots' integrals.

REMUS_AUTOPILOT_INTEGRALS = ("speed", "heading", "pitch", "depth")


def _skew(a: np.ndarray) -> np.ndarray:
    """S(a) with S(a) b = a x b."""
    return np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])


def remus_mass(v: Mapping[str, float]) -> tuple[np.ndarray, np.ndarray]:
    """(M_RB, M_A) (6, 6) about the centre of buoyancy (Fossen Eqs. 3.44 and 6.?): M_RB =
    [[m I, -m S(r_g)], [m S(r_g), I_g]] with I_g = diag(I_xx, I_yy, I_zz) (Prestero's inertias are about
    the origin); M_A = minus the added-mass derivatives, Prestero's Table C.5."""
    m = v["m"]
    rg = np.array([v["x_g"], v["y_g"], v["z_g"]])
    mrb = np.zeros((6, 6))
    mrb[:3, :3] = m * np.eye(3)
    mrb[:3, 3:] = -m * _skew(rg)
    mrb[3:, :3] = m * _skew(rg)
    mrb[3:, 3:] = np.diag([v["I_xx"], v["I_yy"], v["I_zz"]])
    ma = np.zeros((6, 6))
    ma[0, 0] = -v["X_udot"]
    ma[1, 1], ma[1, 5] = -v["Y_vdot"], -v["Y_rdot"]
    ma[2, 2], ma[2, 4] = -v["Z_wdot"], -v["Z_qdot"]
    ma[3, 3] = -v["K_pdot"]
    ma[4, 2], ma[4, 4] = -v["M_wdot"], -v["M_qdot"]
    ma[5, 1], ma[5, 5] = -v["N_vdot"], -v["N_rdot"]
    return mrb, ma


def remus_coriolis(mass: np.ndarray, nu: np.ndarray) -> np.ndarray:
    """C(nu) (6, 6) of a symmetric mass matrix (Fossen's m2c, Eq. 3.46 / 6.43):
    [[0, -S(M11 nu1 + M12 nu2)], [-S(M11 nu1 + M12 nu2), -S(M21 nu1 + M22 nu2)]], skew-symmetric."""
    a1 = mass[:3, :3] @ nu[:3] + mass[:3, 3:] @ nu[3:]
    a2 = mass[3:, :3] @ nu[:3] + mass[3:, 3:] @ nu[3:]
    c = np.zeros((6, 6))
    c[:3, 3:] = -_skew(a1)
    c[3:, :3] = -_skew(a1)
    c[3:, 3:] = -_skew(a2)
    return c


def remus_lift(v: Mapping[str, float]) -> dict[str, float]:
    """Prestero's combined coefficients less their added-mass (Munk) parts, which C_A(nu) nu already has:
    body and fin lift alone. From C_A nu: Y_ur has X_udot, Z_uq has -X_udot, M_uw has X_udot - Z_wdot,
    M_uq has -Z_qdot, N_uv has Y_vdot - X_udot, N_ur has Y_rdot."""
    return {
        "Y_uv": v["Y_uv"], "Y_ur": v["Y_ur"] - v["X_udot"],
        "Z_uw": v["Z_uw"], "Z_uq": v["Z_uq"] + v["X_udot"],
        "M_uw": v["M_uw"] - (v["X_udot"] - v["Z_wdot"]), "M_uq": v["M_uq"] + v["Z_qdot"],
        "N_uv": v["N_uv"] - (v["Y_vdot"] - v["X_udot"]), "N_ur": v["N_ur"] - v["Y_rdot"],
    }


def remus_rotation(phi: float, theta: float, psi: float) -> np.ndarray:
    """R_nb(Theta) (3, 3): body to F (Fossen Eq. 2.18, zyx convention)."""
    cf, sf, ct, st, cp, sp = math.cos(phi), math.sin(phi), math.cos(theta), math.sin(theta), math.cos(psi), math.sin(psi)
    return np.array([[cp * ct, -sp * cf + cp * st * sf, sp * sf + cp * cf * st],
                     [sp * ct, cp * cf + sf * st * sp, -cp * sf + st * sp * cf],
                     [-st, ct * sf, ct * cf]])


def remus_euler_rates(phi: float, theta: float) -> np.ndarray:
    """T(Theta) (3, 3): Theta' = T (p, q, r) (Fossen Eq. 2.29)."""
    cf, sf, ct, tt = math.cos(phi), math.sin(phi), math.cos(theta), math.tan(theta)
    return np.array([[1.0, sf * tt, cf * tt], [0.0, cf, -sf], [0.0, sf / ct, cf / ct]])


def remus_forces(v: Mapping[str, float], eta: np.ndarray, nu: np.ndarray, act: np.ndarray) -> np.ndarray:
    """tau - C_RB(nu) nu - C_A(nu) nu - D(nu) nu - g(eta) (6,): every force and moment on the hull.

    D(nu) nu: linear damping, quadratic crossflow drag and lift (remus_lift). g(eta) (Fossen Eq. 4.6,
    the origin at the centre of buoyancy): the weight W at r_g and the buoyancy B at the origin.
    tau: the propeller's thrust and torque X_prop s, K_prop s with s = (n/n_ref)|n/n_ref|; the rudder
    Y_uudr u^2 dr, N_uudr u^2 dr; the stern planes Z_uuds u^2 ds, M_uuds u^2 ds."""
    u, vv, w, p, q, r = nu
    phi, theta = eta[3], eta[4]
    mrb, ma = remus_mass(v)
    lift = remus_lift(v)
    n, dr, ds = act
    s = (n / v["n_ref"]) * abs(n / v["n_ref"])
    tau = np.array([v["X_prop"] * s, v["Y_uudr"] * u * u * dr, v["Z_uuds"] * u * u * ds,
                    v["K_prop"] * s, v["M_uuds"] * u * u * ds, v["N_uudr"] * u * u * dr])
    damping = np.array([
        v["X_u"] * u + v["X_uu"] * u * abs(u),
        v["Y_v"] * vv + v["Y_vv"] * vv * abs(vv) + v["Y_rr"] * r * abs(r) + lift["Y_uv"] * u * vv + lift["Y_ur"] * u * r,
        v["Z_w"] * w + v["Z_ww"] * w * abs(w) + v["Z_qq"] * q * abs(q) + lift["Z_uw"] * u * w + lift["Z_uq"] * u * q,
        v["K_p"] * p + v["K_pp"] * p * abs(p),
        v["M_q"] * q + v["M_ww"] * w * abs(w) + v["M_qq"] * q * abs(q) + lift["M_uw"] * u * w + lift["M_uq"] * u * q,
        v["N_r"] * r + v["N_vv"] * vv * abs(vv) + v["N_rr"] * r * abs(r) + lift["N_uv"] * u * vv + lift["N_ur"] * u * r,
    ])
    W, B = v["W"], v["B"]
    xg, yg, zg = v["x_g"], v["y_g"], v["z_g"]
    cf, sf, ct, st = math.cos(phi), math.sin(phi), math.cos(theta), math.sin(theta)
    g = np.array([(W - B) * st, -(W - B) * ct * sf, -(W - B) * ct * cf,
                  -yg * W * ct * cf + zg * W * ct * sf, zg * W * st + xg * W * ct * cf,
                  -xg * W * ct * sf - yg * W * st])
    coriolis = (remus_coriolis(mrb, nu) + remus_coriolis(ma, nu)) @ nu
    return tau + damping - coriolis - g


def remus_derivative(v: Mapping[str, float], eta: np.ndarray, nu: np.ndarray, act: np.ndarray):
    """(eta', nu') (6,), (6,): eta' = [R(Theta) nu1; T(Theta) nu2], nu' = M^-1 forces, M = M_RB + M_A."""
    mrb, ma = remus_mass(v)
    phi, theta, psi = eta[3:]
    deta = np.concatenate([remus_rotation(phi, theta, psi) @ nu[:3], remus_euler_rates(phi, theta) @ nu[3:]])
    return deta, np.linalg.solve(mrb + ma, remus_forces(v, eta, nu, act))


def remus_rk4(v: Mapping[str, float], eta: np.ndarray, nu: np.ndarray, act: np.ndarray, dt: float):
    """One classical Runge-Kutta step of (eta, nu) with the actuators held."""
    k1 = remus_derivative(v, eta, nu, act)
    k2 = remus_derivative(v, eta + 0.5 * dt * k1[0], nu + 0.5 * dt * k1[1], act)
    k3 = remus_derivative(v, eta + 0.5 * dt * k2[0], nu + 0.5 * dt * k2[1], act)
    k4 = remus_derivative(v, eta + dt * k3[0], nu + dt * k3[1], act)
    eta = eta + dt / 6.0 * (k1[0] + 2.0 * k2[0] + 2.0 * k3[0] + k4[0])
    nu = nu + dt / 6.0 * (k1[1] + 2.0 * k2[1] + 2.0 * k3[1] + k4[1])
    return eta, nu


def remus_trim_speed(v: Mapping[str, float], n: float) -> float:
    """Steady straight speed (m/s) at n rpm, fins level and no lift: X_prop s = -X_u u - X_uu u^2."""
    s = (n / v["n_ref"]) * abs(n / v["n_ref"])
    a, b, c = -v["X_uu"], -v["X_u"], v["X_prop"] * s
    return (-b + math.sqrt(b * b + 4.0 * a * c)) / (2.0 * a)


def remus_revolutions(v: Mapping[str, float], thrust: float) -> float:
    """The revolutions (rpm) whose thrust is `thrust` (N): n = n_ref sgn(T) sqrt(|T| / X_prop)."""
    return v["n_ref"] * math.copysign(math.sqrt(abs(thrust) / v["X_prop"]), thrust)


def _to_fossen(x: np.ndarray) -> np.ndarray:
    """A world vector (2 or 3,) in F (3,): (x, -y, -z); z = 0 for a 2-D one."""
    return np.array([x[0], -x[1], -x[2] if len(x) == 3 else 0.0])


def remus_initial_state(q: np.ndarray, p: np.ndarray, target_position: Any, v: Mapping[str, float]) -> dict:
    """The state of REMUS vehicles starting at q, p (N, D): level (phi = 0), pitched along p's climb,
    heading along p's horizontal direction (toward the target where that is zero), swimming straight
    at u = |p| with the revolutions that hold it, fins level; the references at the start."""
    n = len(q)
    state = {"eta": np.zeros((n, 6)), "nu": np.zeros((n, 6)), "act": np.zeros((n, 3)),
             "ref": np.zeros((n, 4)), "integral": np.zeros((n, 4))}
    target = np.asarray(target_position, dtype=float)
    for i in range(n):
        pos, vel, toward = _to_fossen(q[i]), _to_fossen(p[i]), _to_fossen(target - q[i])
        horizontal = math.hypot(vel[0], vel[1])
        psi = math.atan2(vel[1], vel[0]) if horizontal > 0 else math.atan2(toward[1], toward[0])
        speed = math.sqrt(horizontal * horizontal + vel[2] * vel[2])
        theta = math.atan2(-vel[2], horizontal)
        state["eta"][i] = [pos[0], pos[1], pos[2], 0.0, theta, psi]
        state["nu"][i, 0] = speed
        state["act"][i, 0] = remus_revolutions(v, -v["X_u"] * speed - v["X_uu"] * speed * speed)
        state["ref"][i] = [horizontal, psi, pos[2], vel[2]]
    return state


def remus_autopilot(v: Mapping[str, float], eta: np.ndarray, nu: np.ndarray, ref: np.ndarray,
                    integral: np.ndarray, u_cmd: np.ndarray, dt: float, dim: int):
    """Guidance and autopilots of one vehicle for one step: (commands (n_c, dr_c, ds_c), ref, integral).

    Guidance: the reference (speed, heading) does what the surge-yaw model would under the command:
    it aims at its velocity + a dt, turns toward the aim at most r_ref, moves its speed toward the aim's
    component along the new heading by at most a_ref dt within [-u_astern, u_max] (u_max: the steady
    speed at n_max); it is kept within heading_leash of the vehicle's heading and leash of its surge speed. Its
    heading psi_r, turn rate r_r and speed change a_r over the step feed the autopilots. In 3-D the
    reference vertical speed moves by the command's (F: down) part, within w_max up, w_dive down and
    `leash` of the vehicle's; the reference depth moves with it, within z_leash of the vehicle's. In 2-D the reference
    depth stays where the vehicle started.

    Speed (thrust T, then n = n_ref sgn(T) sqrt(|T|/X_prop), in [-n_max, n_max]): the surge set-point
    U_r = max(s_r, min(u_fin, |aim|) |sin e_psi|, u_depth in 3-D) for a reference speed s_r >= 0, s_r astern (with the vertical
    reference speed added in 3-D, its sign kept),
    T = -X_u U_r - X_uu U_r|U_r| + (m - X_udot) a_r + K_pu e + K_iu int e, e = U_r - u.
    Heading (yaw moment, then dr = N / (N_uudr u_f^2), u_f = max(u, u_fin)): N = -K_ppsi e_psi -
    K_dpsi (r - r_r) - K_ipsi int e_psi, e_psi = psi - psi_r wrapped. Depth and pitch: the vertical
    speed wanted w_d = w_r - K_pz e_z - K_iz int e_z (e_z = z - z_r, F), the pitch set-point
    theta_d = -asin(w_d / u_f) within +-theta_max, the pitch moment M = -K_ptheta e_theta - K_dtheta q -
    K_itheta int e_theta (e_theta = theta - theta_d), ds = M / (M_uuds u_f^2). An integral grows only
    while its command is within its limit (delta_max; |n| <= n_max)."""
    u, _, _, _, q, r = nu
    theta, psi = eta[4], eta[5]
    ref = ref.copy()
    integral = integral.copy()
    a = _to_fossen(u_cmd)
    climb = (remus_rotation(eta[3], theta, psi) @ nu[:3])[2]
    u_max = remus_trim_speed(v, v["n_max"])
    # horizontal reference: a surge-yaw vehicle aiming at v_r + a dt
    speed_old, psi_old = ref[0], ref[1]
    aim = speed_old * np.array([math.cos(psi_old), math.sin(psi_old)]) + a[:2] * dt
    turn = 0.0
    if aim[0] != 0.0 or aim[1] != 0.0:
        turn = min(max(float(_wrap(np.array(math.atan2(aim[1], aim[0]) - psi_old))) / dt, -v["r_ref"]), v["r_ref"])
    lead = min(max(float(_wrap(np.array(psi_old + turn * dt - psi))), -v["heading_leash"]), v["heading_leash"])
    psi_r = float(_wrap(np.array(psi + lead)))
    wanted = aim[0] * math.cos(psi_r) + aim[1] * math.sin(psi_r)
    speed_r = speed_old + min(max(wanted - speed_old, -v["a_ref"] * dt), v["a_ref"] * dt)
    speed_r = min(max(speed_r, -v["u_astern"]), u_max)
    speed_r = min(max(speed_r, u - v["leash"]), u + v["leash"])
    ref[0], ref[1] = speed_r, psi_r
    turn_r = float(_wrap(np.array(psi_r - psi_old))) / dt
    accel_r = (speed_r - speed_old) / dt
    # vertical reference
    if dim == 3:
        w_r = min(max(ref[3] + a[2] * dt, -v["w_max"]), v["w_dive"])  # F: z down, a dive positive
        w_r = min(max(w_r, climb - v["leash"]), climb + v["leash"])
        z_r = ref[2] + w_r * dt
        z_r = min(max(z_r, eta[2] - v["z_leash"]), eta[2] + v["z_leash"])
        ref[2], ref[3] = z_r, w_r
    w_r, z_r = ref[3], ref[2]
    # speed: the reference's, at least steerage way while the heading is off, and u_depth in 3-D
    e_psi = float(_wrap(np.array(psi - psi_r)))
    steerage = min(v["u_fin"], math.hypot(aim[0], aim[1])) * abs(math.sin(e_psi))
    floor = v["u_depth"] if dim == 3 else 0.0
    surge_r = max(speed_r, steerage, floor) if speed_r >= 0.0 else speed_r
    total_r = math.copysign(math.sqrt(surge_r * surge_r + w_r * w_r), surge_r)
    e_u = total_r - u
    m_u = v["m"] - v["X_udot"]
    thrust_ff = -v["X_u"] * total_r - v["X_uu"] * total_r * abs(total_r) + m_u * accel_r
    # the speed integral starts again from zero when the reference falls below steerage way
    if abs(total_r) < v["u_fin"] and abs(speed_old) >= v["u_fin"]:
        integral[0] = 0.0
    i_u = integral[0] + e_u * dt
    n_c = remus_revolutions(v, thrust_ff + v["K_pu"] * e_u + v["K_iu"] * i_u)
    if abs(n_c) <= v["n_max"]:
        integral[0] = i_u
    n_c = min(max(n_c, -v["n_max"]), v["n_max"])
    u_f = max(u, v["u_fin"])
    # heading
    i_psi = integral[1] + e_psi * dt
    dr_c = (-v["K_ppsi"] * e_psi - v["K_dpsi"] * (r - turn_r) - v["K_ipsi"] * i_psi) / (v["N_uudr"] * u_f * u_f)
    if abs(dr_c) <= v["delta_max"]:
        integral[1] = i_psi
    # depth and pitch
    e_z = eta[2] - z_r
    i_z = integral[3] + e_z * dt
    w_d = w_r - v["K_pz"] * e_z - v["K_iz"] * i_z
    sin_d = -w_d / u_f
    low, high = remus_pitch_limits(v, dim)
    if low <= sin_d <= high:
        integral[3] = i_z
    theta_d = math.asin(min(max(sin_d, low), high))
    e_theta = theta - theta_d
    i_theta = integral[2] + e_theta * dt
    ds_c = (-v["K_ptheta"] * e_theta - v["K_dtheta"] * q - v["K_itheta"] * i_theta) / (v["M_uuds"] * u_f * u_f)
    if abs(ds_c) <= v["delta_max"]:
        integral[2] = i_theta
    return np.array([n_c, dr_c, ds_c]), ref, integral


def remus_pitch_limits(v: Mapping[str, float], dim: int) -> tuple[float, float]:
    """The bounds of sin theta_d: +-sin theta_max, and in 3-D no steeper (nose down if light, up if heavy)
    than the pitch at which the thrust at n_max holds u_depth against the drag and (W - B) sin theta."""
    limit = math.sin(v["theta_max"])
    low, high = -limit, limit
    if dim == 3:
        u = v["u_depth"]
        s = (v["n_max"] / v["n_ref"]) * (v["n_max"] / v["n_ref"])
        spare = max(v["X_prop"] * s + v["X_u"] * u + v["X_uu"] * u * u, 0.0)
        light = v["B"] - v["W"]
        if light > 0.0:
            low = max(low, -spare / light)
        elif light < 0.0:
            high = min(high, spare / -light)
    return low, high


def remus_actuate(v: Mapping[str, float], act: np.ndarray, command: np.ndarray, dt: float) -> np.ndarray:
    """The actuators after one step: n -> n_c + (n - n_c) exp(-dt/T_n) (a first-order lag, the command
    held over the step); each fin toward its command within +-delta_max, moving at most delta_rate_max dt."""
    out = act.copy()
    out[0] = command[0] + (act[0] - command[0]) * math.exp(-dt / v["T_n"])
    for k in (1, 2):
        wanted = min(max(command[k], -v["delta_max"]), v["delta_max"])
        step = v["delta_rate_max"] * dt
        out[k] = act[k] + min(max(wanted - act[k], -step), step)
    return out


def remus_step(q: np.ndarray, p: np.ndarray, state: dict, u: np.ndarray, dt: float, v: Mapping[str, float]):
    """One step of REMUS vehicles under the commands u (N, D): autopilots, actuators, then one Runge-Kutta
    step with the actuators held. The positions come from q (in 3-D; in 2-D the depth is the vehicle's
    own), so a current's drift added to q carries over. Returns (q, p, state); p = R(Theta) nu1 in the
    world."""
    dim = q.shape[1]
    state = {k: a.copy() for k, a in state.items()}
    q, p = q.copy(), p.copy()
    for i in range(len(q)):
        eta = state["eta"][i].copy()
        pos = _to_fossen(q[i])
        eta[0], eta[1] = pos[0], pos[1]
        if dim == 3:
            eta[2] = pos[2]
        nu = state["nu"][i]
        command, state["ref"][i], state["integral"][i] = remus_autopilot(
            v, eta, nu, state["ref"][i], state["integral"][i], u[i], dt, dim)
        act = remus_actuate(v, state["act"][i], command, dt)
        eta, nu = remus_rk4(v, eta, nu, act, dt)
        eta[3:] = [float(_wrap(np.array(eta[3]))), eta[4], float(_wrap(np.array(eta[5])))]
        state["eta"][i], state["nu"][i], state["act"][i] = eta, nu, act
        world = _to_fossen(remus_rotation(*eta[3:]) @ nu[:3])  # the half turn is its own inverse
        q[i] = _to_fossen(eta[:3])[:dim]
        p[i] = world[:dim]
    return q, p, state
