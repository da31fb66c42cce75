//! Obstacle terms u^o: exponential repulsion and the velocity repulsion F_v (Shoal's model §3.2), and the
//! classic alternatives of §3.4: Khatib, the paper's literal Eq. 17 and Ge–Cui. ρ_k is the distance
//! from the obstacle's centre; each term sums over obstacles in their listed order.

use super::{check_positive, check_range, Agent};
use crate::error::{Error, Result};
use crate::vector::Vector;
use serde::{Deserialize, Serialize};

/// `(ρ/L)^n`, with an exact integer power where n is integral (the common n = 2).
#[inline]
fn scaled_power(rho: f64, l: f64, n: f64) -> f64 {
    let x = rho / l;
    if n == 2.0 {
        x * x
    } else {
        x.powf(n)
    }
}

/// Peak location s_p = ((n−1)/(γn))^{1/n} of the exponential repulsion in units of L_o.
fn peak_fraction(gamma: f64, n: f64) -> f64 {
    ((n - 1.0) / (gamma * n)).powf(1.0 / n)
}

/// `U_rep,k = λ α_o exp(−γ (ρ_k/L_o,k)^n)`, force `λ α_o γ n ρ^{n−1} L^{−n} exp(−γ(ρ/L)^n) â_k`.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ExponentialRepulsion {
    /// Potential scale λ (m²/s²), > 0. The barrier at the surface is λ α_o exp(−γ s_p^n).
    pub lambda: f64,
    /// Amplitude α_o (dimensionless), > 0.
    pub alpha_o: f64,
    /// Exponent coefficient γ (dimensionless), > 0.
    pub gamma: f64,
    /// Shape exponent n, > 1.
    pub n: f64,
    /// Length scale L_o (m), > 0, the same for every obstacle; when absent, L_o,k = R_k/s_p puts the force
    /// peak on each obstacle's surface.
    #[serde(default)]
    pub l_o: Option<f64>,
}

impl ExponentialRepulsion {
    pub(crate) fn validate(&self, key: &str) -> Result<()> {
        check_positive(key, "lambda", self.lambda)?;
        check_positive(key, "alpha_o", self.alpha_o)?;
        check_positive(key, "gamma", self.gamma)?;
        check_above_one(key, self.n)?;
        if let Some(l) = self.l_o {
            check_positive(key, "l_o", l)?;
        }
        Ok(())
    }

    /// L_o,k (m) for an obstacle of radius R_k.
    pub fn length_scale(&self, radius: f64) -> f64 {
        self.l_o
            .unwrap_or_else(|| radius / peak_fraction(self.gamma, self.n))
    }

    /// Force magnitude (m/s²) at centre distance ρ for an obstacle of radius R.
    #[inline]
    pub fn magnitude(&self, rho: f64, radius: f64) -> f64 {
        let l = self.length_scale(radius);
        let x = scaled_power(rho, l, self.n);
        // ρ^{n−1} L^{−n} = x / ρ; written via x so that ρ = 0 gives 0 rather than 0/0.
        let rho_pow = if self.n == 2.0 {
            rho / (l * l)
        } else {
            (rho / l).powf(self.n - 1.0) / l
        };
        self.lambda * self.alpha_o * self.gamma * self.n * rho_pow * (-self.gamma * x).exp()
    }

    #[inline]
    pub fn eval<const D: usize>(&self, agent: &Agent<'_, D>) -> Vector<D> {
        let mut u = Vector::ZERO;
        for obstacle in agent.obstacles {
            let (rho, a) = obstacle.offset(agent.q);
            u += a * self.magnitude(rho, obstacle.radius);
        }
        u
    }
}

fn check_above_one(key: &str, n: f64) -> Result<()> {
    if n > 1.0 {
        Ok(())
    } else {
        Err(Error::invalid(
            format!("{key}.n"),
            n,
            "must be > 1 so the force vanishes at the centre",
        ))
    }
}

/// `F_v,k = k_v w_k max(0, −p_i·â_k) â_k`, `w_k = min(1, exp(−γ[(ρ_k/L)^n − (R_k/L)^n]))`: pushes back
/// only while the AUV closes on the obstacle, fully at the surface and fading like the static field.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct VelocityRepulsion {
    /// Gain k_v (1/s), ≥ 0. Raising it brakes approaches harder.
    pub k_v: f64,
    /// Profile coefficient γ, > 0 (normally the exponential repulsion's).
    pub gamma: f64,
    /// Profile exponent n, > 1.
    pub n: f64,
    /// Length scale L_o (m); absent: R_k/s_p, as for the exponential repulsion.
    #[serde(default)]
    pub l_o: Option<f64>,
}

impl VelocityRepulsion {
    pub(crate) fn validate(&self, key: &str) -> Result<()> {
        check_range(key, "k_v", self.k_v, 0.0, f64::INFINITY)?;
        check_positive(key, "gamma", self.gamma)?;
        check_above_one(key, self.n)?;
        if let Some(l) = self.l_o {
            check_positive(key, "l_o", l)?;
        }
        Ok(())
    }

    #[inline]
    pub fn eval<const D: usize>(&self, agent: &Agent<'_, D>) -> Vector<D> {
        let mut u = Vector::ZERO;
        for obstacle in agent.obstacles {
            let (rho, a) = obstacle.offset(agent.q);
            let closing = -agent.p.dot(a);
            if closing <= 0.0 {
                continue;
            }
            let l = self
                .l_o
                .unwrap_or_else(|| obstacle.radius / peak_fraction(self.gamma, self.n));
            let excess = scaled_power(rho, l, self.n) - scaled_power(obstacle.radius, l, self.n);
            let w = (-self.gamma * excess).exp().min(1.0);
            u += a * (self.k_v * w * closing);
        }
        u
    }
}

/// Khatib: `U = ½η(1/ρ − 1/ρ0)²` for ρ ≤ ρ0, `F = η(1/ρ − 1/ρ0) ρ^{−2} â`.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct KhatibRepulsion {
    /// Gain η (m³/s²), > 0.
    pub eta: f64,
    /// Influence distance ρ0 from the centre (m), > 0.
    pub rho0: f64,
}

impl KhatibRepulsion {
    pub(crate) fn validate(&self, key: &str) -> Result<()> {
        check_positive(key, "eta", self.eta)?;
        check_positive(key, "rho0", self.rho0)
    }

    #[inline]
    pub fn eval<const D: usize>(&self, agent: &Agent<'_, D>) -> Vector<D> {
        let mut u = Vector::ZERO;
        for obstacle in agent.obstacles {
            let (rho, a) = obstacle.offset(agent.q);
            if rho > 0.0 && rho <= self.rho0 {
                u += a * (self.eta * (1.0 / rho - 1.0 / self.rho0) / (rho * rho));
            }
        }
        u
    }
}

/// The paper's literal Eq. 17 (ρ0 := ρ_g): `U = ½η(1/ρ − 1/ρ_g)²` for ρ < ρ_g,
/// `F = η(1/ρ − 1/ρ_g)(â/ρ² + n_RG/ρ_g²)`: it also pulls toward the target.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct PaperLiteralRepulsion {
    /// Gain η (m³/s²), > 0.
    pub eta: f64,
}

impl PaperLiteralRepulsion {
    pub(crate) fn validate(&self, key: &str) -> Result<()> {
        check_positive(key, "eta", self.eta)
    }

    #[inline]
    pub fn eval<const D: usize>(&self, agent: &Agent<'_, D>) -> Vector<D> {
        let to_goal = agent.target - agent.q;
        let rho_g = to_goal.norm();
        if rho_g == 0.0 {
            return Vector::ZERO;
        }
        let n_rg = to_goal * (1.0 / rho_g);
        let mut u = Vector::ZERO;
        for obstacle in agent.obstacles {
            let (rho, a) = obstacle.offset(agent.q);
            if rho > 0.0 && rho < rho_g {
                let k = self.eta * (1.0 / rho - 1.0 / rho_g);
                u += (a * (1.0 / (rho * rho)) + n_rg * (1.0 / (rho_g * rho_g))) * k;
            }
        }
        u
    }
}

/// Ge–Cui: `U = ½η(1/ρ − 1/ρ0)² ρ_g^κ` for ρ ≤ ρ0, so the repulsion vanishes at the target (GNRON remedy).
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct GeCuiRepulsion {
    /// Gain η (m^{3−κ}/s²), > 0.
    pub eta: f64,
    /// Influence distance ρ0 from the centre (m), > 0.
    pub rho0: f64,
    /// Goal-distance exponent κ, > 0.
    pub kappa: f64,
}

impl GeCuiRepulsion {
    pub(crate) fn validate(&self, key: &str) -> Result<()> {
        check_positive(key, "eta", self.eta)?;
        check_positive(key, "rho0", self.rho0)?;
        check_positive(key, "kappa", self.kappa)
    }

    #[inline]
    pub fn eval<const D: usize>(&self, agent: &Agent<'_, D>) -> Vector<D> {
        let to_goal = agent.target - agent.q;
        let rho_g = to_goal.norm();
        let n_rg = to_goal.unit_or_zero();
        let mut u = Vector::ZERO;
        for obstacle in agent.obstacles {
            let (rho, a) = obstacle.offset(agent.q);
            if rho > 0.0 && rho <= self.rho0 {
                let gap = 1.0 / rho - 1.0 / self.rho0;
                let radial = self.eta * gap * rho_g.powf(self.kappa) / (rho * rho);
                let goalward =
                    0.5 * self.kappa * self.eta * gap * gap * rho_g.powf(self.kappa - 1.0);
                u += a * radial + n_rg * goalward;
            }
        }
        u
    }
}
