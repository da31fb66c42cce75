"""The terms of the control law ``u_i = Σ terms``, as scenario data (``[[controller.terms]] type = "..."``).

Each field is named after the paper's symbol and states its unit and valid range; the engine enforces
the ranges. Forces are accelerations (m/s²): the vehicles are unit-mass double integrators.

A term is one class here (a subclass of ``TermModel`` with its ``type``), beside its Rust file in
``crates/shoal-core/src/control/``; the union of all of them is made from the subclasses.
"""

from __future__ import annotations

from typing import ClassVar, Literal

import numpy as np
from pydantic import Field

from shoal.spec.limits import MAX_INTEGER
from shoal.spec.model import SpecModel, tagged_union


class TermModel(SpecModel):
    """A term of the control law."""

    #: Whether the term acts on obstacles: an obstacle-avoidance method replaces exactly these.
    acts_on_obstacles: ClassVar[bool] = False


class Formation(TermModel):
    """Olfati-Saber's α-lattice term (paper Eq. 12, corrected)."""

    type: Literal["formation"] = "formation"
    c1_alpha: float = Field(description="gradient gain c1α, ≥ 0: stiffness of the lattice")
    c2_alpha: float = Field(description="velocity-consensus gain c2α (1/s), ≥ 0")
    epsilon: float = Field(0.1, description="σ-norm parameter ε, in (0, 1]")
    d: float = Field(description="lattice spacing d (m), 0 < d < r")
    r: float = Field(description="interaction range r (m), > d")
    h: float = Field(0.2, description="bump-function knee h, in (0, 1)")
    a: float = Field(5.0, description="action-function a, 0 < a ≤ b")
    b: float = Field(5.0, description="action-function b, ≥ a")

    def pair_gains(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """For two AUVs ``x`` (m, any shape) apart: the pull of the gradient term on each, along the line
        between them, c1α·φ_α(‖x‖_σ)·σ'(x) (m/s², > 0 toward the other), and the velocity consensus's
        damping of their relative motion on each, c2α·a_ij (1/s). docs/model.md, the α-term."""
        eps = self.epsilon

        def sigma(y):
            return (np.sqrt(1.0 + eps * y * y) - 1.0) / eps

        def bump(z):
            return np.where(z < self.h, 1.0, np.where(z <= 1.0, 0.5 * (1.0 + np.cos(np.pi * (z - self.h) / (1.0 - self.h))), 0.0))

        c = abs(self.a - self.b) / np.sqrt(4.0 * self.a * self.b)
        z = sigma(x) - sigma(self.d)
        phi = 0.5 * ((self.a + self.b) * (z + c) / np.sqrt(1.0 + (z + c) ** 2) + (self.a - self.b))
        a_ij = bump(sigma(x) / sigma(self.r))
        return self.c1_alpha * a_ij * phi * x / np.sqrt(1.0 + eps * x * x), self.c2_alpha * a_ij


class ExponentialAttraction(TermModel):
    """U = λα_g[1 − exp(−β(ρ_g/L_g)^m)], with a constant-magnitude (conic) far field beyond the force peak."""

    type: Literal["exponential_attraction"] = "exponential_attraction"
    lambda_: float = Field(alias="lambda", description="potential scale λ (m²/s²), > 0")
    alpha_g: float = Field(description="amplitude α_g, > 0")
    beta: float = Field(description="exponent coefficient β, > 0")
    m: float = Field(2.0, description="shape exponent m, ≥ 1")
    l_g: float = Field(description="length scale L_g (m), > 0")
    conic: bool = Field(True, description="constant force f* beyond the peak ρ* = L_g((m−1)/(βm))^(1/m)")
    printed_sign: bool = Field(False, description="the paper's sign as printed (pushes away from the target)")


class ClassicAttraction(TermModel):
    """U = ξρ_g^m, F = mξρ_g^(m−1) n_RG (paper Eqs. 14–15)."""

    type: Literal["classic_attraction"] = "classic_attraction"
    xi: float = Field(description="target coefficient ξ (m^(2−m)/s²), > 0")
    m: float = Field(2.0, description="shape exponent m, ≥ 1")


class GammaAgent(TermModel):
    """Olfati-Saber's γ-agent: u = −c1γ σ1(q_i − g) − c2γ p_i."""

    type: Literal["gamma_agent"] = "gamma_agent"
    c1_gamma: float = Field(description="position gain c1γ (m/s²), ≥ 0")
    c2_gamma: float = Field(description="velocity gain c2γ (1/s), ≥ 0")


class Damping(TermModel):
    """Absolute damping −c2γ p_i (missing from the paper)."""

    type: Literal["damping"] = "damping"
    c2_gamma: float = Field(description="damping rate c2γ (1/s), ≥ 0; critical for the target well: 2√(λα_gβm)/L_g")


class ExponentialRepulsion(TermModel):
    """U = λα_o exp(−γ(ρ_k/L_o,k)^n) around each obstacle centre."""

    acts_on_obstacles = True

    type: Literal["exponential_repulsion"] = "exponential_repulsion"
    lambda_: float = Field(alias="lambda", description="potential scale λ (m²/s²), > 0")
    alpha_o: float = Field(description="amplitude α_o, > 0")
    gamma: float = Field(description="exponent coefficient γ, > 0")
    n: float = Field(2.0, description="shape exponent n, > 1")
    l_o: float | None = Field(None, description="length scale L_o (m), > 0; absent: R_k/s_p, the force peak on the surface")


class VelocityRepulsion(TermModel):
    """F_v = k_v w_k max(0, −p_i·â_k) â_k: brakes an AUV closing on an obstacle."""

    acts_on_obstacles = True

    type: Literal["velocity_repulsion"] = "velocity_repulsion"
    k_v: float = Field(description="gain k_v (1/s), ≥ 0")
    gamma: float = Field(2.0, description="profile coefficient γ, > 0")
    n: float = Field(2.0, description="profile exponent n, > 1")
    l_o: float | None = Field(None, description="length scale L_o (m), > 0; absent: R_k/s_p")


class KhatibRepulsion(TermModel):
    """Khatib: U = ½η(1/ρ − 1/ρ0)² for ρ ≤ ρ0."""

    acts_on_obstacles = True

    type: Literal["khatib_repulsion"] = "khatib_repulsion"
    eta: float = Field(description="gain η (m³/s²), > 0")
    rho0: float = Field(description="influence distance from the centre ρ0 (m), > 0")


class PaperLiteralRepulsion(TermModel):
    """The paper's Eq. 17 read literally, ρ0 := ρ_g."""

    acts_on_obstacles = True

    type: Literal["paper_literal_repulsion"] = "paper_literal_repulsion"
    eta: float = Field(description="gain η (m³/s²), > 0")


class GeCuiRepulsion(TermModel):
    """Ge–Cui: U = ½η(1/ρ − 1/ρ0)² ρ_g^κ for ρ ≤ ρ0."""

    acts_on_obstacles = True

    type: Literal["ge_cui_repulsion"] = "ge_cui_repulsion"
    eta: float = Field(description="gain η, > 0")
    rho0: float = Field(description="influence distance from the centre ρ0 (m), > 0")
    kappa: float = Field(description="goal-distance exponent κ, > 0")


class BetaAgents(TermModel):
    """Olfati-Saber's β-agents: a virtual agent on each obstacle's surface repels the AUV."""

    acts_on_obstacles = True

    type: Literal["beta_agents"] = "beta_agents"
    c1_beta: float = Field(description="gradient gain c1β, ≥ 0 (keep above c1α)")
    c2_beta: float = Field(description="velocity gain c2β (1/s), ≥ 0")
    d_prime: float = Field(description="desired distance to the surface d′ (m), > 0")
    r_prime: float = Field(description="obstacle interaction range r′ (m), > 0")
    h: float = Field(0.9, description="bump-function knee h, in (0, 1)")
    epsilon: float = Field(0.1, description="σ-norm parameter ε, in (0, 1]")


class Orca(TermModel):
    """ORCA (RVO2's optimal reciprocal collision avoidance) as the whole control law: u = (v_ORCA − p)/τ_v."""

    acts_on_obstacles = True

    type: Literal["orca"] = "orca"
    radius: float | None = Field(None, description="the AUV's radius (m), > 0: two radii are the distance kept; "
                                 "default: the vehicle's hull radius")
    max_speed: float | None = Field(None, description="largest speed (m/s), > 0; default: the vehicle's v_max, "
                                      "or twice the preferred speed for a vehicle without one (RVO2's examples)")
    preferred_speed: float = Field(1.0, description="preferred speed toward the goal (m/s), > 0; slower within 1 s of it")
    neighbour_distance: float = Field(15.0, description="neighbours farther than this are ignored (m), > 0")
    max_neighbours: int = Field(10, ge=1, le=MAX_INTEGER, description="at most this many nearest neighbours are considered, ≥ 1")
    time_horizon: float = Field(10.0, description="collisions with neighbours are avoided within this horizon (s), > 0")
    time_horizon_obstacles: float = Field(10.0, description="collisions with obstacles are avoided within this horizon (s), > 0")
    time_step: float | None = Field(None, description="time constant τ_v of the acceleration toward the chosen velocity "
                                    "(s), > 0; default: the integrator's dt (RVO2's velocity update)")



class Vasarhelyi(TermModel):
    """Vásárhelyi's flocking law (Science Robotics 2018) as the whole control law: u = (v_d − p)/τ, v_d the sum of
    its repulsion, friction (velocity alignment), shill (obstacle) and target terms capped at v_max (docs/methods.md).
    The defaults are the published optimised parameters as SwarmLab's param_vasarhelyi.m gives them."""

    acts_on_obstacles = True

    type: Literal["vasarhelyi"] = "vasarhelyi"
    v_flock: float | None = Field(None, description="preferred speed toward the goal v_flock (m/s), > 0; default: 6/7 of "
                                  "v_max (SwarmLab's v_ref = 6 m/s of max_v = 7 m/s)")
    v_max: float | None = Field(None, description="largest commanded speed v_max (m/s), > 0; default: the vehicle's top "
                                "speed, or 7 m/s (SwarmLab's max_v) for a vehicle without one")
    r0_rep: float = Field(25.0, description="repulsion range r0_rep (m), > 0 (SwarmLab: its reference distance d_ref, 25 m)")
    p_rep: float = Field(0.03, description="repulsion gain p_rep (1/s), ≥ 0")
    r0_frict: float = Field(85.3, description="stopping-point offset of the alignment r0_frict (m), ≥ 0")
    c_frict: float = Field(0.05, description="alignment coefficient C_frict, ≥ 0")
    v_frict: float = Field(0.63, description="velocity slack of the alignment v_frict (m/s), ≥ 0")
    p_frict: float = Field(3.2, description="gain of the alignment's braking curve p_frict (1/s), > 0")
    a_frict: float = Field(4.16, description="deceleration of the alignment's braking curve a_frict (m/s²), > 0")
    r0_shill: float = Field(0.3, description="stopping-point offset of the walls r0_shill (m), ≥ 0")
    v_shill: float = Field(13.6, description="speed of the shill agents v_shill (m/s), ≥ 0")
    p_shill: float = Field(3.55, description="gain of the walls' braking curve p_shill (1/s), > 0")
    a_shill: float = Field(3.02, description="deceleration of the walls' braking curve a_shill (m/s²), > 0")
    neighbour_distance: float = Field(150.0, description="neighbours farther than this are ignored (m), > 0 (SwarmLab's r)")
    time_constant: float = Field(1.0, description="time constant τ of the acceleration toward the desired velocity (s), > 0")

TERM_CLASSES = tuple(TermModel.__subclasses__())
Term = tagged_union("controller", "term", *TERM_CLASSES)
TERM_TYPES = {cls.model_fields["type"].default for cls in TERM_CLASSES}
#: The term types that act on obstacles.
OBSTACLE_TERMS = frozenset(cls.model_fields["type"].default for cls in TERM_CLASSES if cls.acts_on_obstacles)
