//! Olfati-Saber β-agents (Shoal's model §3.4): each obstacle is represented by the virtual agent on its
//! surface nearest to the AUV, which repels it and damps its velocity component toward the surface.
//!
//! The β-agent sits at the closest surface point q̂_k and moves with `p̂_k = v_k + μ_k P_k (p_i − v_k)`,
//! P_k = I − â_k â_kᵀ the projection on the tangent plane, v_k the obstacle's velocity (zero if fixed) and
//! μ_k = R_k/ρ_k on discs, spheres and a pillar's side (Olfati-Saber's formula), 1 on every other surface.

use super::{check_positive, check_range, Agent};
use crate::error::{Error, Result};
use crate::potentials::{bump, phi_beta, sigma_norm_of_squared, sigma_norm_scalar};
use crate::vector::Vector;
use serde::{Deserialize, Serialize};

/// `u^β = c1β Σ φ_β(‖q̂_k − q_i‖_σ) n̂_k + c2β Σ b_k (p̂_k − p_i)` over obstacles with ‖q̂_k − q_i‖ < r′.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct BetaAgents {
    /// Gradient gain c1β (1/s² per unit φ_β), ≥ 0; keep it above c1α so obstacles win over neighbours.
    pub c1_beta: f64,
    /// Velocity gain c2β (1/s), ≥ 0.
    pub c2_beta: f64,
    /// Desired distance to the obstacle surface d′ (m), > 0 (Olfati-Saber: 0.6·d).
    pub d_prime: f64,
    /// Obstacle interaction range r′ (m), > 0 (Olfati-Saber: 1.2·d′).
    pub r_prime: f64,
    /// Bump-function knee h, in (0, 1) (Olfati-Saber: 0.9).
    #[serde(default = "default_h")]
    pub h: f64,
    /// σ-norm parameter ε, in (0, 1].
    #[serde(default = "default_epsilon")]
    pub epsilon: f64,
}

fn default_h() -> f64 {
    0.9
}

fn default_epsilon() -> f64 {
    0.1
}

impl BetaAgents {
    pub(crate) fn validate(&self, key: &str) -> Result<()> {
        check_range(key, "c1_beta", self.c1_beta, 0.0, f64::INFINITY)?;
        check_range(key, "c2_beta", self.c2_beta, 0.0, f64::INFINITY)?;
        check_positive(key, "d_prime", self.d_prime)?;
        check_positive(key, "r_prime", self.r_prime)?;
        if !(self.h > 0.0 && self.h < 1.0) {
            return Err(Error::invalid(
                format!("{key}.h"),
                self.h,
                "must be in (0, 1)",
            ));
        }
        if !(self.epsilon > 0.0 && self.epsilon <= 1.0) {
            return Err(Error::invalid(
                format!("{key}.epsilon"),
                self.epsilon,
                "must be in (0, 1]",
            ));
        }
        Ok(())
    }

    pub(crate) fn prepare(&self) -> PreparedBeta {
        PreparedBeta {
            spec: self.clone(),
            d_beta: sigma_norm_scalar(self.d_prime, self.epsilon),
            r_prime_squared: self.r_prime * self.r_prime,
        }
    }
}

#[derive(Clone, Debug)]
pub(crate) struct PreparedBeta {
    spec: BetaAgents,
    d_beta: f64,
    r_prime_squared: f64,
}

impl PreparedBeta {
    pub fn r_prime(&self) -> f64 {
        self.spec.r_prime
    }

    #[inline]
    pub fn eval<const D: usize>(&self, agent: &Agent<'_, D>) -> Vector<D> {
        let (qi, pi) = (agent.q, agent.p);
        let mut gradient = Vector::ZERO;
        let mut consensus = Vector::ZERO;
        for (_, obstacle) in agent.obstacles() {
            let Some((_, a, q_hat, mu)) = obstacle.beta_point(qi) else {
                continue;
            };
            let p_hat = if obstacle.moves() {
                let v = obstacle.velocity;
                v + (pi - v - a * a.dot(pi - v)) * mu
            } else {
                (pi - a * a.dot(pi)) * mu
            };
            let z = q_hat - qi;
            let n2 = z.norm_squared();
            if n2 >= self.r_prime_squared {
                continue;
            }
            let z_sigma = sigma_norm_of_squared(n2, self.spec.epsilon);
            let n_hat = z * (1.0 / (1.0 + self.spec.epsilon * n2).sqrt());
            gradient += n_hat * phi_beta(z_sigma, self.d_beta, self.spec.h);
            consensus += (p_hat - pi) * bump(z_sigma / self.d_beta, self.spec.h);
        }
        gradient * self.spec.c1_beta + consensus * self.spec.c2_beta
    }
}
