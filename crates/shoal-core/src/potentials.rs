//! The scalar building blocks of the formation and β-agent terms (Olfati-Saber 2006; Shoal's model §3.1).
//!
//! All distances are in metres. The σ-norm is not dimensionally homogeneous, so ε only has its
//! documented meaning with distances in metres.

use crate::vector::Vector;

/// σ-norm `‖z‖_σ = (1/ε)[√(1 + ε‖z‖²) − 1]` of a vector.
pub fn sigma_norm<const D: usize>(z: Vector<D>, epsilon: f64) -> f64 {
    sigma_norm_of_squared(z.norm_squared(), epsilon)
}

/// σ-norm of a scalar distance `x` (m): `r_α = sigma_norm_scalar(r, ε)`.
pub fn sigma_norm_scalar(x: f64, epsilon: f64) -> f64 {
    sigma_norm_of_squared(x * x, epsilon)
}

/// σ-norm from the squared Euclidean norm, so the hot loop takes one square root per pair.
#[inline]
pub fn sigma_norm_of_squared(norm_squared: f64, epsilon: f64) -> f64 {
    ((1.0 + epsilon * norm_squared).sqrt() - 1.0) / epsilon
}

/// Gradient of the σ-norm, `σ_ε(z) = z / √(1 + ε‖z‖²)`.
pub fn sigma_grad<const D: usize>(z: Vector<D>, epsilon: f64) -> Vector<D> {
    z * (1.0 / (1.0 + epsilon * z.norm_squared()).sqrt())
}

/// `σ1(x) = x / √(1 + x²)`.
#[inline]
pub fn sigma1(x: f64) -> f64 {
    x / (1.0 + x * x).sqrt()
}

/// Vector form `σ1(z) = z / √(1 + ‖z‖²)` (the γ-agent term).
pub fn sigma1_vec<const D: usize>(z: Vector<D>) -> Vector<D> {
    z * (1.0 / (1.0 + z.norm_squared()).sqrt())
}

/// `x^e` for x ≥ 0, with the common exponents 0, 1 and 2 done without pow (~20× slower).
#[inline]
pub fn power(x: f64, e: f64) -> f64 {
    if e == 2.0 {
        x * x
    } else if e == 1.0 {
        x
    } else if e == 0.0 {
        1.0
    } else {
        x.powf(e)
    }
}

/// Bump function ρ_h: 1 on [0, h), a half cosine down to 0 on [h, 1], 0 elsewhere. C¹, values in [0, 1].
#[inline]
pub fn bump(z: f64, h: f64) -> f64 {
    bump_scaled(z, h, 1.0 / (1.0 - h))
}

/// [`bump`] with `1/(1 − h)` given, for callers that evaluate it for many z.
#[inline]
fn bump_scaled(z: f64, h: f64, inv_width: f64) -> f64 {
    if (0.0..h).contains(&z) {
        1.0
    } else if (h..=1.0).contains(&z) {
        0.5 * (1.0 + cos_pi((z - h) * inv_width))
    } else {
        0.0
    }
}

/// `cos(πt)` for t in [0, 1], within 4·10⁻¹⁶ of the exact value: the bump is evaluated for every
/// neighbour pair at every step, and this polynomial costs a fraction of a general-purpose cosine.
#[inline]
fn cos_pi(t: f64) -> f64 {
    // cos(πt) = −sin(x) with x = π(t − ½) in [−π/2, π/2]; the sine's Taylor series to x^19 leaves
    // less than (π/2)^21/21! ≈ 2.5·10⁻¹⁶.
    const SINE: [f64; 10] = [
        1.0,
        -1.0 / 6.0,
        1.0 / 120.0,
        -1.0 / 5_040.0,
        1.0 / 362_880.0,
        -1.0 / 39_916_800.0,
        1.0 / 6_227_020_800.0,
        -1.0 / 1_307_674_368_000.0,
        1.0 / 355_687_428_096_000.0,
        -1.0 / 121_645_100_408_832_000.0,
    ];
    let x = std::f64::consts::PI * (t - 0.5);
    let x2 = x * x;
    let mut s = SINE[9];
    for c in SINE[..9].iter().rev() {
        s = s * x2 + c;
    }
    (-x * s).clamp(-1.0, 1.0)
}

/// Uneven sigmoid `φ(z) = ½[(a+b)σ1(z+c) + (a−b)]`, `c = |a−b|/√(4ab)`, so φ(0) = 0 and φ ∈ (−b, a).
#[inline]
pub fn phi(z: f64, a: f64, b: f64) -> f64 {
    let c = (a - b).abs() / (4.0 * a * b).sqrt();
    0.5 * ((a + b) * sigma1(z + c) + (a - b))
}

/// Parameters of the pair action φ_α, with the σ-norm constants precomputed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PairAction {
    /// `r_α = ‖r‖_σ`
    pub r_alpha: f64,
    /// `d_α = ‖d‖_σ`
    pub d_alpha: f64,
    pub h: f64,
    pub a: f64,
    pub b: f64,
    /// `c = |a−b|/√(4ab)`
    c: f64,
    /// `1/r_α` and `1/(1 − h)`: the pair loop multiplies instead of dividing.
    inv_r_alpha: f64,
    inv_width: f64,
}

impl PairAction {
    pub fn new(epsilon: f64, d: f64, r: f64, h: f64, a: f64, b: f64) -> Self {
        let r_alpha = sigma_norm_scalar(r, epsilon);
        PairAction {
            r_alpha,
            d_alpha: sigma_norm_scalar(d, epsilon),
            h,
            a,
            b,
            c: (a - b).abs() / (4.0 * a * b).sqrt(),
            inv_r_alpha: 1.0 / r_alpha,
            inv_width: 1.0 / (1.0 - h),
        }
    }

    /// Truncated action `φ_α(z) = ρ_h(z/r_α) φ(z − d_α)`, for z a σ-norm distance.
    #[inline]
    pub fn phi_alpha(&self, z: f64) -> f64 {
        self.adjacency(z) * self.phi(z)
    }

    /// The untruncated action `φ(z − d_α)`, so a caller that has `a_ij` need not recompute the bump.
    #[inline]
    pub fn phi(&self, z: f64) -> f64 {
        0.5 * ((self.a + self.b) * sigma1(z - self.d_alpha + self.c) + (self.a - self.b))
    }

    /// Adjacency weight `a_ij = ρ_h(z/r_α)`.
    #[inline]
    pub fn adjacency(&self, z: f64) -> f64 {
        bump_scaled(z * self.inv_r_alpha, self.h, self.inv_width)
    }

    /// Pair potential `ψ_α(z) = ∫_{d_α}^{z} φ_α(s) ds` (m²/s² per unit gain), ≥ 0, constant for z ≥ r_α.
    pub fn psi_alpha(&self, z: f64) -> f64 {
        let z = z.min(self.r_alpha);
        // Split at the bump's knee so each piece is smooth and Gauss–Legendre converges fast.
        let knee = self.h * self.r_alpha;
        let (lo, hi, sign) = if z >= self.d_alpha {
            (self.d_alpha, z, 1.0)
        } else {
            (z, self.d_alpha, -1.0)
        };
        let mut total = 0.0;
        let mut pieces = vec![lo];
        if lo < knee && knee < hi {
            pieces.push(knee);
        }
        pieces.push(hi);
        for w in pieces.windows(2) {
            total += integrate(|s| self.phi_alpha(s), w[0], w[1]);
        }
        sign * total
    }
}

/// β-agent action `φ_β(z) = ρ_h(z/d_β)[σ1(z − d_β) − 1]`, for z a σ-norm distance.
#[inline]
pub fn phi_beta(z: f64, d_beta: f64, h: f64) -> f64 {
    bump(z / d_beta, h) * (sigma1(z - d_beta) - 1.0)
}

/// Composite 5-point Gauss–Legendre quadrature on 64 panels: ~1e-14 relative on smooth integrands.
fn integrate(f: impl Fn(f64) -> f64, lo: f64, hi: f64) -> f64 {
    const NODES: [f64; 5] = [
        0.0,
        -0.538_469_310_105_683_1,
        0.538_469_310_105_683_1,
        -0.906_179_845_938_664,
        0.906_179_845_938_664,
    ];
    const WEIGHTS: [f64; 5] = [
        0.568_888_888_888_888_9,
        0.478_628_670_499_366_5,
        0.478_628_670_499_366_5,
        0.236_926_885_056_189_1,
        0.236_926_885_056_189_1,
    ];
    const PANELS: usize = 64;
    let width = (hi - lo) / PANELS as f64;
    let mut total = 0.0;
    for k in 0..PANELS {
        let mid = lo + (k as f64 + 0.5) * width;
        for (x, w) in NODES.iter().zip(WEIGHTS) {
            total += w * f(mid + 0.5 * width * x);
        }
    }
    0.5 * width * total
}

#[cfg(test)]
mod tests {
    use super::*;

    const EPS: f64 = 0.1;

    fn close(a: f64, b: f64) {
        assert!((a - b).abs() < 1e-6, "{a} != {b}");
    }

    #[test]
    fn sigma_norm_table() {
        let z = Vector([3.0, 4.0]);
        close(sigma_norm(z, EPS), 8.708287);
        let g = sigma_grad(z, EPS);
        close(g.0[0], 1.603567);
        close(g.0[1], 2.138090);
        close(sigma_norm(Vector([1.0, 0.0]), EPS), 0.488088);
        close(sigma_norm_scalar(7.0, EPS), 14.289916);
        close(sigma_norm_scalar(8.4, EPS), 18.383094);
        close(sigma_norm_scalar(4.2, EPS), 6.625282);
        close(sigma_norm_scalar(5.04, EPS), 8.815313);
    }

    #[test]
    fn bump_table() {
        let rows = [
            (0.1, 1.0, 1.0),
            (0.5, 0.691342, 1.0),
            (0.6, 0.5, 1.0),
            (0.9, 0.038060, 1.0),
            (0.95, 0.009607, 0.5),
            (1.0, 0.0, 0.0),
            (1.5, 0.0, 0.0),
        ];
        for (z, h02, h09) in rows {
            close(bump(z, 0.2), h02);
            close(bump(z, 0.9), h09);
        }
    }

    #[test]
    fn cos_pi_matches_the_cosine() {
        for k in 0..=10_000 {
            let t = k as f64 / 10_000.0;
            let exact = (std::f64::consts::PI * t).cos();
            assert!((cos_pi(t) - exact).abs() < 1e-15, "t = {t}");
        }
        assert_eq!(bump(0.2, 0.2), 1.0);
        assert!(bump(1.0, 0.2).abs() < 1e-16);
    }

    #[test]
    fn phi_table() {
        close(phi(0.0, 5.0, 5.0), 0.0);
        close(phi(1.0, 5.0, 5.0), 3.535534);
        close((1.0f64 - 5.0).abs() / (4.0f64 * 5.0).sqrt(), 0.894427);
        close(phi(0.0, 1.0, 5.0), 0.0);
        close(phi(1e12, 1.0, 5.0), 1.0);
        close(phi(-1e12, 1.0, 5.0), -5.0);
    }

    #[test]
    fn pair_action_table() {
        let pa = PairAction::new(EPS, 7.0, 8.4, 0.2, 5.0, 5.0);
        let rows = [
            (3.0, 3.784049, -4.976847, 0.999868, 2.176429),
            (5.0, 8.708287, -3.631804, 0.737926, 2.672612),
            (6.0, 11.447611, -2.148122, 0.455439, 2.797514),
            (7.0, 14.289916, 0.0, 0.179265, 2.881854),
            (7.5, 15.739075, 0.319577, 0.077656, 2.913858),
            (8.0, 17.202941, 0.074744, 0.015805, 2.940858),
            (8.4, 18.383094, 0.0, 0.0, 2.959508),
        ];
        for (dist, zs, phia, aij, nij) in rows {
            let z = sigma_norm_scalar(dist, EPS);
            close(z, zs);
            close(pa.phi_alpha(z), phia);
            close(pa.adjacency(z), aij);
            close(sigma_grad(Vector([dist, 0.0]), EPS).norm(), nij);
        }
        for (dist, psi) in [(3.0, 33.526282), (5.0, 11.372870), (8.4, 0.735901)] {
            close(pa.psi_alpha(sigma_norm_scalar(dist, EPS)), psi);
        }
    }

    #[test]
    fn phi_beta_table() {
        let d_beta = sigma_norm_scalar(4.2, EPS);
        for (dist, phib, bk) in [
            (1.0, -1.986984, 1.0),
            (3.0, -1.943280, 1.0),
            (4.0, -1.245049, 0.859982),
            (4.2, 0.0, 0.0),
        ] {
            let z = sigma_norm_scalar(dist, EPS);
            close(phi_beta(z, d_beta, 0.9), phib);
            close(bump(z / d_beta, 0.9), bk);
        }
    }
}
