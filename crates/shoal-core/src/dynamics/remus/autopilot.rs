//! Guidance and autopilots of the REMUS 100: the swarm's commanded acceleration u becomes heading, speed
//! and depth set-points, and those become the propeller's revolutions and the fins' angles (PID
//! controllers with successive loop closure, as Fossen 2021 ch. 16; gains in docs/vehicles.md).
//!
//! **Guidance.** The reference is what the surge–yaw model would do under u: it aims at v_r + u dt (v_r
//! its own velocity), turns toward it at most r_ref, changes its speed toward the aim's component along
//! its new heading by at most a_ref dt, within [−u_astern, u_max] (u_max: the steady speed at n_max;
//! astern it backs away from what it must not run into); limits that sit inside the REMUS's envelope.
//! It is kept within `heading_leash` of the vehicle's heading and `leash` of its surge speed, so it
//! never runs away from a vehicle that cannot follow. Its heading ψ_r, turn rate r_r and change of
//! speed a_r (over the step) are the autopilots' set-points and feed-forward.
//! In 3-D a reference vertical speed moves by u's vertical part (within w_max up and w_dive down, and
//! `leash` of the vehicle's) and a reference depth with it (within `z_leash`); in 2-D the reference depth stays where
//! the vehicle started.
//!
//! **Speed**: the surge set-point U_r = max(s_r, min(u_fin, |aim|) |sin e_ψ|) for a reference speed
//! s_r ≥ 0 (steerage way while the heading is off and the command wants it to move: a torpedo turns
//! only while it moves; none where the command wants it to stop), s_r astern, with the reference
//! vertical speed added in 3-D; a thrust T = −X_u U_r − X_uu U_r|U_r| + (m − X_u̇) a_r + K_pu e + K_iu ∫e
//! (e = U_r − u), then n = n_ref sgn(T) √(|T|/X_prop) in [−n_max, n_max] (astern to brake).
//! **Heading**: a yaw moment N = −K_pψ e_ψ − K_dψ (r − r_r) − K_iψ ∫e_ψ (e_ψ = ψ − ψ_r, wrapped), then
//! δr = N / (N_uuδr u_f²), u_f = max(u, u_fin): the moment the rudder makes at this speed.
//! **Depth and pitch**: a vertical speed w_d = w_r − K_pz e_z − K_iz ∫e_z (e_z = z − z_r), the pitch
//! set-point θ_d = −asin(w_d / u_f) within ±theta_max (in 3-D also no steeper than the propeller at n_max
//! holds u_depth against the drag and the buoyancy's pull along the hull: for the 7 N light REMUS 13.7°
//! nose down), a pitch moment M = −K_pθ e_θ − K_dθ q − K_iθ ∫e_θ,
//! then δs = M / (M_uuδs u_f²). Each integral grows only while its command is within its limit; the
//! speed integral starts again from zero when the reference falls below steerage way.
//!
//! **Actuators**: n follows its command through a first-order lag (time constant T_n, the command held
//! over the step: exact); each fin moves toward its command, within ±delta_max, by at most
//! delta_rate_max dt.

use super::model::{rotation, Body, Remus, Remus100Spec};
use crate::dynamics::wrap;

/// The guidance and autopilots of one compiled REMUS.
pub struct Autopilot<'a> {
    remus: &'a Remus,
}

impl<'a> Autopilot<'a> {
    pub fn new(remus: &'a Remus) -> Self {
        Autopilot { remus }
    }

    /// The commands (n_c rpm, δr_c, δs_c rad) for one step under the acceleration `a` (F, m/s²); updates
    /// the body's reference and integrals.
    pub fn command(&self, body: &mut Body, a: [f64; 3], dt: f64, dim: usize) -> [f64; 3] {
        let remus = self.remus;
        let v = &remus.spec;
        let (eta, nu) = (body.eta, body.nu);
        let (u, q, r) = (nu[0], nu[4], nu[5]);
        let (theta, psi) = (eta[4], eta[5]);
        let rot = rotation(eta[3], theta, psi);
        let climb = rot[2][0] * nu[0] + rot[2][1] * nu[1] + rot[2][2] * nu[2];
        let reference = &mut body.reference;
        let integral = &mut body.integral;

        // Horizontal reference: a surge-yaw vehicle within the REMUS's envelope, aiming at v_r + a dt.
        let (speed_old, psi_old) = (reference[0], reference[1]);
        let (sin_r, cos_r) = psi_old.sin_cos();
        let aim = [speed_old * cos_r + a[0] * dt, speed_old * sin_r + a[1] * dt];
        let mut turn = 0.0;
        if aim[0] != 0.0 || aim[1] != 0.0 {
            turn = (wrap(aim[1].atan2(aim[0]) - psi_old) / dt).clamp(-v.r_ref, v.r_ref);
        }
        let lead = wrap(psi_old + turn * dt - psi).clamp(-v.heading_leash, v.heading_leash);
        let psi_r = wrap(psi + lead);
        let (sin_r, cos_r) = psi_r.sin_cos();
        let wanted = aim[0] * cos_r + aim[1] * sin_r;
        let speed_r = (speed_old + (wanted - speed_old).clamp(-v.a_ref * dt, v.a_ref * dt))
            .clamp(-v.u_astern, remus.u_max)
            .clamp(u - v.leash, u + v.leash);
        reference[0] = speed_r;
        reference[1] = psi_r;
        let turn_r = wrap(psi_r - psi_old) / dt;
        let accel_r = (speed_r - speed_old) / dt;

        // Vertical reference.
        if dim == 3 {
            // F's z is down: a dive is positive.
            let w_r = (reference[3] + a[2] * dt).clamp(-v.w_max, v.w_dive);
            let w_r = w_r.clamp(climb - v.leash, climb + v.leash);
            let z_r = (reference[2] + w_r * dt).clamp(eta[2] - v.z_leash, eta[2] + v.z_leash);
            reference[2] = z_r;
            reference[3] = w_r;
        }
        let (z_r, w_r) = (reference[2], reference[3]);

        // Speed: the reference's, but at least steerage way while the heading is off and the command
        // wants the vehicle to move (a torpedo turns only while it moves).
        let e_psi = wrap(psi - psi_r);
        let steerage = v.u_fin.min(aim[0].hypot(aim[1])) * e_psi.sin().abs();
        // In 3-D at least u_depth: slower, the stern planes cannot trim the buoyancy, the nose falls and
        // the vehicle sinks (docs/vehicles.md).
        let floor = if dim == 3 { v.u_depth } else { 0.0 };
        let surge_r = if speed_r >= 0.0 {
            speed_r.max(steerage).max(floor)
        } else {
            speed_r
        };
        let total_r = (surge_r * surge_r + w_r * w_r).sqrt().copysign(surge_r);
        let e_u = total_r - u;
        let m_u = v.m - v.X_udot;
        let thrust_ff = -v.X_u * total_r - v.X_uu * total_r * total_r.abs() + m_u * accel_r;
        // When the reference falls below steerage way (the vehicle told to slow to a rest) the speed
        // integral starts again from zero: wound up in turns, where the vehicle lags its reference, it
        // would push the vehicle onward.
        if total_r.abs() < v.u_fin && speed_old.abs() >= v.u_fin {
            integral[0] = 0.0;
        }
        let i_u = integral[0] + e_u * dt;
        let n_c = remus.revolutions(thrust_ff + v.K_pu * e_u + v.K_iu * i_u);
        if n_c.abs() <= v.n_max {
            integral[0] = i_u;
        }
        let n_c = n_c.clamp(-v.n_max, v.n_max);
        let u_f = u.max(v.u_fin);

        // Heading.
        let i_psi = integral[1] + e_psi * dt;
        let dr_c = (-v.K_ppsi * e_psi - v.K_dpsi * (r - turn_r) - v.K_ipsi * i_psi)
            / (v.N_uudr * u_f * u_f);
        if dr_c.abs() <= v.delta_max {
            integral[1] = i_psi;
        }

        // Depth and pitch.
        let e_z = eta[2] - z_r;
        let i_z = integral[3] + e_z * dt;
        let w_d = w_r - v.K_pz * e_z - v.K_iz * i_z;
        let sin_d = -w_d / u_f;
        let (low, high) = remus.pitch_limits(dim);
        if (low..=high).contains(&sin_d) {
            integral[3] = i_z;
        }
        let theta_d = sin_d.clamp(low, high).asin();
        let e_theta = theta - theta_d;
        let i_theta = integral[2] + e_theta * dt;
        let ds_c = (-v.K_ptheta * e_theta - v.K_dtheta * q - v.K_itheta * i_theta)
            / (v.M_uuds * u_f * u_f);
        if ds_c.abs() <= v.delta_max {
            integral[2] = i_theta;
        }
        [n_c, dr_c, ds_c]
    }
}

/// The actuators after one step: n → n_c + (n − n_c) e^(−dt/T_n); each fin toward its command within
/// ±delta_max, moving at most delta_rate_max dt.
pub fn actuate(v: &Remus100Spec, act: &[f64; 3], command: &[f64; 3], dt: f64) -> [f64; 3] {
    let mut out = *act;
    out[0] = command[0] + (act[0] - command[0]) * (-dt / v.T_n).exp();
    let step = v.delta_rate_max * dt;
    for k in 1..3 {
        let wanted = command[k].clamp(-v.delta_max, v.delta_max);
        out[k] = act[k] + (wanted - act[k]).clamp(-step, step);
    }
    out
}
