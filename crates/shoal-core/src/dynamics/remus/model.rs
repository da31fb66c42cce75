//! The REMUS 100's model: its parameters, its state beyond q and p (the body), and Fossen's equations of
//! its motion (see the folder's description).

use crate::error::{Error, Result};
use crate::vector::Vector;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// Which values a parameter may take.
#[derive(Clone, Copy)]
enum Range {
    Any,
    Positive,
    NonNegative,
    Negative,
    NonPositive,
}

fn check(name: &str, value: f64, range: Range) -> Result<()> {
    let key = format!("vehicle.{name}");
    if !value.is_finite() {
        return Err(Error::invalid(key, value, "must be finite"));
    }
    let (ok, rule) = match range {
        Range::Any => (true, ""),
        Range::Positive => (value > 0.0, "must be > 0"),
        Range::NonNegative => (value >= 0.0, "must be >= 0"),
        Range::Negative => (value < 0.0, "must be < 0"),
        Range::NonPositive => (value <= 0.0, "must be <= 0"),
    };
    if ok {
        Ok(())
    } else {
        Err(Error::invalid(key, value, rule))
    }
}

macro_rules! parameters {
    ($($(#[$doc:meta])* $name:ident: $range:ident,)*) => {
        /// The REMUS 100's parameters as written in a world description (`{"type": "remus100", ...}`),
        /// every one given: Shoal's scenario layer fills them from `remus100.toml`, which holds each
        /// one's unit, range and source. Names are Prestero's; units SI, angles in rad, n in rpm.
        #[allow(non_snake_case)]
        #[derive(Clone, Debug, Deserialize, JsonSchema, Serialize, PartialEq)]
        #[serde(deny_unknown_fields)]
        pub struct Remus100Spec {
            $($(#[$doc])* pub $name: f64,)*
        }

        impl Remus100Spec {
            fn check_ranges(&self) -> Result<()> {
                $(check(stringify!($name), self.$name, Range::$range)?;)*
                Ok(())
            }
        }
    };
}

parameters! {
    /// Mass (kg).
    m: Positive,
    /// Weight and buoyancy (N).
    W: Positive,
    B: Positive,
    /// Centre of gravity relative to the centre of buoyancy, the origin (m, body axes).
    x_g: Any,
    y_g: Any,
    z_g: Any,
    /// Moments of inertia about the origin (kg m²).
    I_xx: Positive,
    I_yy: Positive,
    I_zz: Positive,
    /// Added mass (Prestero Table C.5).
    X_udot: NonPositive,
    Y_vdot: NonPositive,
    Y_rdot: Any,
    Z_wdot: NonPositive,
    Z_qdot: Any,
    K_pdot: NonPositive,
    M_wdot: Any,
    M_qdot: NonPositive,
    N_vdot: Any,
    N_rdot: NonPositive,
    /// Combined lift and added-mass cross terms (Prestero).
    Y_uv: Any,
    Y_ur: Any,
    Z_uw: Any,
    Z_uq: Any,
    M_uw: Any,
    M_uq: Any,
    N_uv: Any,
    N_ur: Any,
    /// Quadratic damping (Prestero Tables C.1–C.3).
    X_uu: Negative,
    Y_vv: NonPositive,
    Y_rr: Any,
    Z_ww: NonPositive,
    Z_qq: Any,
    K_pp: NonPositive,
    M_ww: Any,
    M_qq: NonPositive,
    N_vv: Any,
    N_rr: NonPositive,
    /// Linear damping.
    X_u: NonPositive,
    Y_v: NonPositive,
    Z_w: NonPositive,
    K_p: NonPositive,
    M_q: NonPositive,
    N_r: NonPositive,
    /// Propeller: thrust (N) and torque (N m) at n_ref (rpm); the largest revolutions (rpm) and the lag
    /// time constant (s).
    X_prop: Positive,
    K_prop: Any,
    n_ref: Positive,
    n_max: Positive,
    T_n: Positive,
    /// Fins (Prestero Table C.10), their angle limit (rad) and rate limit (rad/s).
    Y_uudr: Any,
    N_uudr: Any,
    Z_uuds: Any,
    M_uuds: Any,
    delta_max: Positive,
    delta_rate_max: Positive,
    /// Guidance: the speed below which the fins are scheduled as at it (and the steerage way), the
    /// reference's acceleration and turn-rate limits, the leashes, the largest vertical speeds (up and
    /// down) and pitch set-point.
    u_fin: Positive,
    /// In 3-D the lowest surge set-point (m/s): the stern planes trim the buoyancy only above a speed.
    u_depth: Positive,
    u_astern: NonNegative,
    a_ref: Positive,
    r_ref: Positive,
    heading_leash: Positive,
    leash: Positive,
    w_max: Positive,
    w_dive: Positive,
    z_leash: Positive,
    theta_max: Positive,
    /// Autopilot gains (docs/vehicles.md).
    K_pu: NonNegative,
    K_iu: NonNegative,
    K_ppsi: NonNegative,
    K_dpsi: NonNegative,
    K_ipsi: NonNegative,
    K_ptheta: NonNegative,
    K_dtheta: NonNegative,
    K_itheta: NonNegative,
    K_pz: NonNegative,
    K_iz: NonNegative,
}

pub type Matrix6 = [[f64; 6]; 6];

/// One REMUS's state beyond the engine's q and p.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Body {
    /// Position in F (m; the north and east parts are refreshed from q each step, the depth too in 3-D)
    /// and the Euler angles φ, θ, ψ (rad).
    pub eta: [f64; 6],
    /// Body velocities u, v, w (m/s) and rates p, q, r (rad/s).
    pub nu: [f64; 6],
    /// The revolutions n (rpm), the rudder δr and the stern planes δs (rad).
    pub act: [f64; 3],
    /// The guidance's reference: horizontal speed (m/s), heading (rad), depth (m) and vertical speed
    /// (m/s), in F.
    pub reference: [f64; 4],
    /// The autopilots' integrals: speed, heading, pitch, depth.
    pub integral: [f64; 4],
}

/// The compiled REMUS 100: its parameters, mass matrices and lift, validated.
#[derive(Clone, Debug, PartialEq)]
pub struct Remus {
    pub spec: Remus100Spec,
    pub rigid: Matrix6,
    pub added: Matrix6,
    pub inverse: Matrix6,
    /// Lift coefficients without their added-mass part: Y_uv, Y_ur, Z_uw, Z_uq, M_uw, M_uq, N_uv, N_ur.
    pub lift: [f64; 8],
    /// The steady straight speed at n_max (m/s): the highest reference speed.
    pub u_max: f64,
}

fn skew(a: [f64; 3]) -> [[f64; 3]; 3] {
    [[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]]
}

/// The inverse of a symmetric positive definite matrix, or None (Gauss–Jordan, checking the pivots of
/// its Cholesky-like elimination stay positive).
fn inverse_spd(a: &Matrix6) -> Option<Matrix6> {
    let mut m = *a;
    let mut inv = [[0.0; 6]; 6];
    for (i, row) in inv.iter_mut().enumerate() {
        row[i] = 1.0;
    }
    for k in 0..6 {
        let pivot = m[k][k];
        if pivot.is_nan() || pivot <= 0.0 {
            return None;
        }
        for j in 0..6 {
            m[k][j] /= pivot;
            inv[k][j] /= pivot;
        }
        for i in 0..6 {
            if i != k {
                let f = m[i][k];
                for j in 0..6 {
                    m[i][j] -= f * m[k][j];
                    inv[i][j] -= f * inv[k][j];
                }
            }
        }
    }
    Some(inv)
}

fn mat_vec(m: &Matrix6, x: &[f64; 6]) -> [f64; 6] {
    let mut out = [0.0; 6];
    for (o, row) in out.iter_mut().zip(m) {
        *o = row.iter().zip(x).map(|(a, b)| a * b).sum();
    }
    out
}

/// C(ν) ν of a symmetric mass matrix in Fossen's parametrisation:
/// C = [[0, −S(a₁)], [−S(a₁), −S(a₂)]], a₁ = M₁₁ν₁ + M₁₂ν₂, a₂ = M₂₁ν₁ + M₂₂ν₂, so
/// C ν = [−a₁ × ν₂; −a₁ × ν₁ − a₂ × ν₂].
pub fn coriolis(mass: &Matrix6, nu: &[f64; 6]) -> [f64; 6] {
    let a = mat_vec(mass, nu);
    let (a1, a2) = ([a[0], a[1], a[2]], [a[3], a[4], a[5]]);
    let (v1, v2) = ([nu[0], nu[1], nu[2]], [nu[3], nu[4], nu[5]]);
    let c1 = cross(a1, v2);
    let c2 = cross(a1, v1);
    let c3 = cross(a2, v2);
    [
        -c1[0],
        -c1[1],
        -c1[2],
        -c2[0] - c3[0],
        -c2[1] - c3[1],
        -c2[2] - c3[2],
    ]
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// R(Θ): body to F (Fossen Eq. 2.18).
pub fn rotation(phi: f64, theta: f64, psi: f64) -> [[f64; 3]; 3] {
    let ((sf, cf), (st, ct), (sp, cp)) = (phi.sin_cos(), theta.sin_cos(), psi.sin_cos());
    [
        [cp * ct, -sp * cf + cp * st * sf, sp * sf + cp * cf * st],
        [sp * ct, cp * cf + sf * st * sp, -cp * sf + st * sp * cf],
        [-st, ct * sf, ct * cf],
    ]
}

fn rotate(r: &[[f64; 3]; 3], x: [f64; 3]) -> [f64; 3] {
    [
        r[0][0] * x[0] + r[0][1] * x[1] + r[0][2] * x[2],
        r[1][0] * x[0] + r[1][1] * x[1] + r[1][2] * x[2],
        r[2][0] * x[0] + r[2][1] * x[1] + r[2][2] * x[2],
    ]
}

/// A world vector in F: (x, −y, −z); z = 0 for a 2-D one. Its own inverse.
pub fn to_fossen<const D: usize>(x: Vector<D>) -> [f64; 3] {
    [x.0[0], -x.0[1], if D == 3 { -x.0[2] } else { 0.0 }]
}

/// An F vector in the world of dimension D (its depth dropped in 2-D).
pub fn to_world<const D: usize>(x: [f64; 3]) -> Vector<D> {
    let mut out = Vector::ZERO;
    out.0[0] = x[0];
    out.0[1] = -x[1];
    if D == 3 {
        out.0[2] = -x[2];
    }
    out
}

impl Remus {
    pub fn new(spec: &Remus100Spec) -> Result<Self> {
        spec.check_ranges()?;
        let v = spec;
        if v.Y_rdot != v.N_vdot {
            return Err(Error::invalid(
                "vehicle.N_vdot",
                v.N_vdot,
                format!(
                    "must equal Y_rdot ({}): the added-mass matrix is symmetric",
                    v.Y_rdot
                ),
            ));
        }
        if v.Z_qdot != v.M_wdot {
            return Err(Error::invalid(
                "vehicle.M_wdot",
                v.M_wdot,
                format!(
                    "must equal Z_qdot ({}): the added-mass matrix is symmetric",
                    v.Z_qdot
                ),
            ));
        }
        if v.N_uudr == 0.0 {
            return Err(Error::invalid(
                "vehicle.N_uudr",
                0.0,
                "must not be 0: the rudder steers by it",
            ));
        }
        if v.M_uuds == 0.0 {
            return Err(Error::invalid(
                "vehicle.M_uuds",
                0.0,
                "must not be 0: the stern planes pitch by it",
            ));
        }
        if v.theta_max >= std::f64::consts::FRAC_PI_2 {
            return Err(Error::invalid(
                "vehicle.theta_max",
                v.theta_max,
                "must be < π/2 rad",
            ));
        }
        let (m, rg) = (v.m, [v.x_g, v.y_g, v.z_g]);
        let s = skew(rg);
        let mut rigid = [[0.0; 6]; 6];
        for i in 0..3 {
            rigid[i][i] = m;
            for j in 0..3 {
                rigid[i][3 + j] = -m * s[i][j];
                rigid[3 + i][j] = m * s[i][j];
            }
        }
        rigid[3][3] = v.I_xx;
        rigid[4][4] = v.I_yy;
        rigid[5][5] = v.I_zz;
        let mut added = [[0.0; 6]; 6];
        added[0][0] = -v.X_udot;
        added[1][1] = -v.Y_vdot;
        added[1][5] = -v.Y_rdot;
        added[2][2] = -v.Z_wdot;
        added[2][4] = -v.Z_qdot;
        added[3][3] = -v.K_pdot;
        added[4][2] = -v.M_wdot;
        added[4][4] = -v.M_qdot;
        added[5][1] = -v.N_vdot;
        added[5][5] = -v.N_rdot;
        let mut mass = rigid;
        for (row, add) in mass.iter_mut().zip(&added) {
            for (x, a) in row.iter_mut().zip(add) {
                *x += a;
            }
        }
        let inverse = inverse_spd(&mass).ok_or_else(|| {
            Error::invalid(
                "vehicle.m",
                m,
                "with these inertias, centre of gravity and added mass the mass matrix is not positive definite",
            )
        })?;
        let lift = [
            v.Y_uv,
            v.Y_ur - v.X_udot,
            v.Z_uw,
            v.Z_uq + v.X_udot,
            v.M_uw - (v.X_udot - v.Z_wdot),
            v.M_uq + v.Z_qdot,
            v.N_uv - (v.Y_vdot - v.X_udot),
            v.N_ur - v.Y_rdot,
        ];
        let mut remus = Remus {
            spec: v.clone(),
            rigid,
            added,
            inverse,
            lift,
            u_max: 0.0,
        };
        remus.u_max = remus.trim_speed(v.n_max);
        if remus.u_max <= v.u_fin {
            return Err(Error::invalid(
                "vehicle.u_fin",
                v.u_fin,
                format!(
                    "must be below the top speed at n_max ({:.3} m/s)",
                    remus.u_max
                ),
            ));
        }
        if v.heading_leash >= std::f64::consts::PI {
            return Err(Error::invalid(
                "vehicle.heading_leash",
                v.heading_leash,
                "must be < π rad",
            ));
        }
        Ok(remus)
    }

    /// The steady straight speed (m/s) at n rpm, fins level, no lift: X_prop s = −X_u u − X_uu u².
    pub fn trim_speed(&self, n: f64) -> f64 {
        let v = &self.spec;
        let s = (n / v.n_ref) * (n / v.n_ref).abs();
        let (a, b, c) = (-v.X_uu, -v.X_u, v.X_prop * s);
        (-b + (b * b + 4.0 * a * c).sqrt()) / (2.0 * a)
    }

    /// The bounds of sin θ_d, the pitch set-point's sine: ±sin theta_max, and in 3-D no steeper (nose down
    /// if the vehicle is light, up if heavy) than the pitch at which the thrust at n_max holds u_depth
    /// against the drag and (W − B) sin θ: steeper, it slows, its stern planes lose their hold against
    /// the Munk moment and it sinks nose down at the limit.
    pub fn pitch_limits(&self, dim: usize) -> (f64, f64) {
        let v = &self.spec;
        let limit = v.theta_max.sin();
        let (mut low, mut high) = (-limit, limit);
        if dim == 3 {
            let s = (v.n_max / v.n_ref) * (v.n_max / v.n_ref);
            let u = v.u_depth;
            let spare = (v.X_prop * s + v.X_u * u + v.X_uu * u * u).max(0.0);
            let light = v.B - v.W;
            if light > 0.0 {
                low = low.max(-spare / light);
            } else if light < 0.0 {
                high = high.min(spare / -light);
            }
        }
        (low, high)
    }

    /// The revolutions (rpm) of thrust T (N): n_ref sgn(T) √(|T| / X_prop).
    pub fn revolutions(&self, thrust: f64) -> f64 {
        let v = &self.spec;
        v.n_ref * (thrust.abs() / v.X_prop).sqrt().copysign(thrust)
    }

    /// τ − C_RB(ν)ν − C_A(ν)ν − D(ν)ν − g(η): every force and moment on the hull.
    pub fn forces(&self, eta: &[f64; 6], nu: &[f64; 6], act: &[f64; 3]) -> [f64; 6] {
        let v = &self.spec;
        let l = &self.lift;
        let [u, vv, w, p, q, r] = *nu;
        let (phi, theta) = (eta[3], eta[4]);
        let [n, dr, ds] = *act;
        let s = (n / v.n_ref) * (n / v.n_ref).abs();
        let tau = [
            v.X_prop * s,
            v.Y_uudr * u * u * dr,
            v.Z_uuds * u * u * ds,
            v.K_prop * s,
            v.M_uuds * u * u * ds,
            v.N_uudr * u * u * dr,
        ];
        let damping = [
            v.X_u * u + v.X_uu * u * u.abs(),
            v.Y_v * vv
                + v.Y_vv * vv * vv.abs()
                + v.Y_rr * r * r.abs()
                + l[0] * u * vv
                + l[1] * u * r,
            v.Z_w * w + v.Z_ww * w * w.abs() + v.Z_qq * q * q.abs() + l[2] * u * w + l[3] * u * q,
            v.K_p * p + v.K_pp * p * p.abs(),
            v.M_q * q + v.M_ww * w * w.abs() + v.M_qq * q * q.abs() + l[4] * u * w + l[5] * u * q,
            v.N_r * r
                + v.N_vv * vv * vv.abs()
                + v.N_rr * r * r.abs()
                + l[6] * u * vv
                + l[7] * u * r,
        ];
        let (wt, b) = (v.W, v.B);
        let ((sf, cf), (st, ct)) = (phi.sin_cos(), theta.sin_cos());
        let g = [
            (wt - b) * st,
            -(wt - b) * ct * sf,
            -(wt - b) * ct * cf,
            -v.y_g * wt * ct * cf + v.z_g * wt * ct * sf,
            v.z_g * wt * st + v.x_g * wt * ct * cf,
            -v.x_g * wt * ct * sf - v.y_g * wt * st,
        ];
        let crb = coriolis(&self.rigid, nu);
        let ca = coriolis(&self.added, nu);
        let mut out = [0.0; 6];
        for k in 0..6 {
            out[k] = tau[k] + damping[k] - (crb[k] + ca[k]) - g[k];
        }
        out
    }

    /// (η̇, ν̇): η̇ = [R(Θ) ν₁; T(Θ) ν₂] (Fossen Eqs. 2.18, 2.29), ν̇ = M⁻¹ forces.
    pub fn derivative(
        &self,
        eta: &[f64; 6],
        nu: &[f64; 6],
        act: &[f64; 3],
    ) -> ([f64; 6], [f64; 6]) {
        let (phi, theta, psi) = (eta[3], eta[4], eta[5]);
        let r = rotation(phi, theta, psi);
        let lin = rotate(&r, [nu[0], nu[1], nu[2]]);
        let ((sf, cf), ct, tt) = (phi.sin_cos(), theta.cos(), theta.tan());
        let (p, q, rr) = (nu[3], nu[4], nu[5]);
        let deta = [
            lin[0],
            lin[1],
            lin[2],
            p + sf * tt * q + cf * tt * rr,
            cf * q - sf * rr,
            sf / ct * q + cf / ct * rr,
        ];
        (deta, mat_vec(&self.inverse, &self.forces(eta, nu, act)))
    }

    /// One classical Runge–Kutta step of (η, ν) over dt with the actuators held.
    pub fn rk4(&self, eta: &mut [f64; 6], nu: &mut [f64; 6], act: &[f64; 3], dt: f64) {
        let at = |e: &[f64; 6], de: &[f64; 6], n: &[f64; 6], dn: &[f64; 6], h: f64| {
            let mut e2 = [0.0; 6];
            let mut n2 = [0.0; 6];
            for k in 0..6 {
                e2[k] = e[k] + h * de[k];
                n2[k] = n[k] + h * dn[k];
            }
            (e2, n2)
        };
        let k1 = self.derivative(eta, nu, act);
        let (e, n) = at(eta, &k1.0, nu, &k1.1, 0.5 * dt);
        let k2 = self.derivative(&e, &n, act);
        let (e, n) = at(eta, &k2.0, nu, &k2.1, 0.5 * dt);
        let k3 = self.derivative(&e, &n, act);
        let (e, n) = at(eta, &k3.0, nu, &k3.1, dt);
        let k4 = self.derivative(&e, &n, act);
        for k in 0..6 {
            eta[k] += dt / 6.0 * (k1.0[k] + 2.0 * k2.0[k] + 2.0 * k3.0[k] + k4.0[k]);
            nu[k] += dt / 6.0 * (k1.1[k] + 2.0 * k2.1[k] + 2.0 * k3.1[k] + k4.1[k]);
        }
    }

    /// ½ νᵀ M ν (J): the kinetic energy with the added mass.
    pub fn kinetic_energy(&self, nu: &[f64; 6]) -> f64 {
        let mut total = 0.0;
        for i in 0..6 {
            for j in 0..6 {
                total += 0.5 * nu[i] * (self.rigid[i][j] + self.added[i][j]) * nu[j];
            }
        }
        total
    }

    /// The velocity of a body in the world: R(Θ) ν₁ turned back from F.
    pub fn world_velocity<const D: usize>(body: &Body) -> Vector<D> {
        let r = rotation(body.eta[3], body.eta[4], body.eta[5]);
        to_world(rotate(&r, [body.nu[0], body.nu[1], body.nu[2]]))
    }

    /// The state of a REMUS starting at q with world velocity p: level (φ = 0), pitched along p's climb,
    /// heading along p's horizontal direction (toward the target `toward` where that is zero), swimming
    /// straight at u = |p| with the revolutions that hold it, fins level; its reference at the start.
    /// Refuses (as `agents.velocities[i]`) a start faster than the top speed.
    pub fn initial_body<const D: usize>(
        &self,
        i: usize,
        q: Vector<D>,
        p: Vector<D>,
        toward: Vector<D>,
    ) -> Result<Body> {
        let (pos, vel, to) = (to_fossen(q), to_fossen(p), to_fossen(toward));
        let horizontal = vel[0].hypot(vel[1]);
        let psi = if horizontal > 0.0 {
            vel[1].atan2(vel[0])
        } else {
            to[1].atan2(to[0])
        };
        let speed = (horizontal * horizontal + vel[2] * vel[2]).sqrt();
        if speed > self.u_max {
            return Err(Error::invalid(
                format!("agents.velocities[{i}]"),
                format!("{:?}", p.0),
                format!(
                    "exceeds the REMUS 100's top speed ({:.3} m/s at n_max = {} rpm)",
                    self.u_max, self.spec.n_max
                ),
            ));
        }
        let theta = (-vel[2]).atan2(horizontal);
        let v = &self.spec;
        let mut body = Body {
            eta: [pos[0], pos[1], pos[2], 0.0, theta, psi],
            ..Body::default()
        };
        body.nu[0] = speed;
        body.act[0] = self.revolutions(-v.X_u * speed - v.X_uu * speed * speed);
        body.reference = [horizontal, psi, pos[2], vel[2]];
        Ok(body)
    }
}
