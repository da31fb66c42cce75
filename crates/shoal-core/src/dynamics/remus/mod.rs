//! The REMUS 100 AUV in six degrees of freedom: Prestero's coefficients (MIT/WHOI thesis, 2001) in
//! Fossen's form (Handbook of Marine Craft Hydrodynamics and Motion Control, 2nd ed., 2021, §8.4.2):
//!
//! ```text
//! η̇ = J(η) ν,    M ν̇ + C_RB(ν) ν + C_A(ν) ν + D(ν) ν + g(η) = τ
//! ```
//!
//! - M = M_RB + M_A: the rigid body about the centre of buoyancy (the origin; the centre of gravity at
//!   r_g) and Prestero's added mass (Table C.5), symmetric.
//! - C_RB, C_A: Fossen's skew-symmetric parametrisation of each mass matrix (his `m2c`), so that
//!   νᵀ C(ν) ν = 0: they move energy between the degrees of freedom and make none. C_A ν is exactly
//!   Prestero's added-mass cross terms (X_wq, X_vr, …, the Munk moments M_uwa, N_uva).
//! - D(ν) ν: linear damping, Prestero's quadratic crossflow drag and rolling resistance, and lift (his
//!   combined coefficients Y_uv, …, N_ur less their added-mass part, which C_A carries).
//! - g(η): the weight W at r_g and the buoyancy B at the origin (Fossen Eq. 4.6).
//! - τ: the propeller's thrust and torque, X_prop s and K_prop s with s = (n/n_ref)|n/n_ref|; the rudder
//!   (Y, N) = (Y_uuδr, N_uuδr) u² δr and the stern planes (Z, M) = (Z_uuδs, M_uuδs) u² δs.
//!
//! **Frames.** Fossen's equations are in a north-east-down frame F with z down; the engine's world has z
//! up. F is the world turned half a turn about x, (x, y, z) ↦ (x, −y, −z), so the REMUS's heading ψ in F
//! is minus its heading in the world. The conversion happens only here, at the boundary: the engine's q
//! and p stay world positions and world velocities through the water (p = R(Θ) ν₁ turned back).
//!
//! Each step integrates (η, ν) by one classical Runge–Kutta step with the actuators held (they move
//! first, see [`autopilot`]). Euler angles: the pitch set-point stays within ±theta_max, far from
//! the ±90° singularity.

mod autopilot;
mod model;

pub use autopilot::{actuate, Autopilot};
pub use model::*;

use crate::vector::Vector;

impl Remus {
    /// One step of one REMUS under the command u (m/s², world): its position from q (north and east; the
    /// depth too in 3-D, so a current's drift added to q carries over), the autopilots, the actuators,
    /// then one Runge–Kutta step; q and p (world) written back.
    pub fn step<const D: usize>(
        &self,
        q: &mut Vector<D>,
        p: &mut Vector<D>,
        body: &mut Body,
        u: Vector<D>,
        dt: f64,
    ) {
        let pos = to_fossen(*q);
        body.eta[0] = pos[0];
        body.eta[1] = pos[1];
        if D == 3 {
            body.eta[2] = pos[2];
        }
        let command = Autopilot::new(self).command(body, to_fossen(u), dt, D);
        body.act = actuate(&self.spec, &body.act, &command, dt);
        let (mut eta, mut nu, act) = (body.eta, body.nu, body.act);
        self.rk4(&mut eta, &mut nu, &act, dt);
        eta[3] = super::wrap(eta[3]);
        eta[5] = super::wrap(eta[5]);
        body.eta = eta;
        body.nu = nu;
        *q = to_world([eta[0], eta[1], eta[2]]);
        *p = Self::world_velocity(body);
    }
}

impl Remus {
    /// The velocity (m/s, world, through the water) the swarm's command acts on: its guidance's
    /// reference, which the command drives exactly (a surge-yaw vehicle within a_ref and r_ref), along
    /// the reference's heading at its speed, and in 3-D its climb.
    pub fn commanded_velocity<const D: usize>(body: &Body) -> Vector<D> {
        let [speed, psi, _, climb] = body.reference;
        let (sin, cos) = psi.sin_cos();
        to_world([speed * cos, speed * sin, climb])
    }

    /// The velocity (m/s, world, through the water) whose stopping path bounds where this REMUS goes:
    /// its own velocity `p`, at its reference's speed where that is more (the vehicle follows its
    /// reference with a lag, so it may yet speed up to it).
    pub fn moving_velocity<const D: usize>(body: &Body, p: Vector<D>) -> Vector<D> {
        let speed = p.norm();
        let reference = body.reference[0].hypot(body.reference[3]);
        if speed > 0.0 && reference > speed {
            p * (reference / speed)
        } else {
            p
        }
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// The parameters of `python/shoal/spec/remus100.toml` (each `name = { value = x, ... }` line).
    pub(crate) fn data_file() -> Remus100Spec {
        let text = include_str!("../../../../../python/shoal/spec/remus100.toml");
        let mut map = serde_json::Map::new();
        for line in text.lines() {
            if let Some((name, rest)) = line.split_once(" = { value = ") {
                let value: f64 = rest.split(',').next().unwrap().trim().parse().unwrap();
                map.insert(name.trim().to_string(), value.into());
            }
        }
        serde_json::from_value(map.into()).expect("every parameter, and no other")
    }

    fn neutral() -> Remus {
        let mut spec = data_file();
        spec.B = spec.W;
        Remus::new(&spec).unwrap()
    }

    /// Runs one REMUS for `seconds` with its autopilots holding a straight course under a zero command,
    /// the revolutions fixed at n and the rudder at `rudder` (rad) if given; returns the body.
    fn run(remus: &Remus, n: f64, rudder: Option<f64>, seconds: f64) -> Body {
        let dt = 0.02;
        let mut body = remus
            .initial_body(
                0,
                Vector([0.0, 0.0, -30.0]),
                Vector([1.5, 0.0, 0.0]),
                Vector([1.0, 0.0, 0.0]),
            )
            .unwrap();
        for _ in 0..(seconds / dt) as usize {
            let mut command = Autopilot::new(remus).command(&mut body, [0.0; 3], dt, 3);
            command[0] = n;
            if let Some(r) = rudder {
                command[1] = r;
            }
            body.act = autopilot::actuate(&remus.spec, &body.act, &command, dt);
            remus.rk4(&mut body.eta, &mut body.nu, &body.act, dt);
        }
        body
    }

    #[test]
    fn steady_surge_at_1500_rpm_is_prestero_s() {
        // Prestero's thrust 3.86 N against X_u|u| = -1.62 kg/m: u = sqrt(3.86 / 1.62) = 1.5436 m/s.
        let body = run(&neutral(), 1500.0, None, 120.0);
        let expected = (3.86f64 / 1.62).sqrt();
        assert!(
            (body.nu[0] - expected).abs() < 1e-3 * expected,
            "u = {}",
            body.nu[0]
        );
        // With his 7 N of buoyancy the vehicle flies nose-down to hold depth, and the lift costs speed.
        let light = run(&Remus::new(&data_file()).unwrap(), 1500.0, None, 120.0);
        assert!(
            (light.nu[0] - expected).abs() < 0.05 * expected,
            "u = {}",
            light.nu[0]
        );
    }

    #[test]
    fn the_propeller_torque_rolls_it_to_its_trim_angle() {
        // K_prop = z_g W cos θ sin φ at trim: φ = asin(-0.543 / (0.0196 × 299)) = -5.32°.
        let remus = neutral();
        let body = run(&remus, 1500.0, None, 120.0);
        let v = &remus.spec;
        let expected = (v.K_prop / (v.z_g * v.W * body.eta[4].cos())).asin();
        assert!((expected.to_degrees() + 5.316).abs() < 1e-3);
        assert!(
            (body.eta[3] - expected).abs() < 1e-3 * expected.abs(),
            "φ = {}",
            body.eta[3]
        );
    }

    #[test]
    fn a_rudder_step_turns_it_on_the_steady_circle_of_prestero_s_equations() {
        // 5° of rudder at 1500 rpm, the depth held by the stern planes, neutral buoyancy. The steady turn
        // solved from the same equations by a root finder (tests/test_remus.py): u = 1.10208 m/s,
        // r = -0.201784 rad/s (11.56°/s to port: Prestero's positive rudder turns the nose to port),
        // turning diameter 2 U / |r| = 11.00 m.
        let body = run(&neutral(), 1500.0, Some(5f64.to_radians()), 200.0);
        let speed = body.nu[0].hypot(body.nu[1]);
        assert!((body.nu[0] - 1.10208).abs() < 1e-3, "u = {}", body.nu[0]);
        assert!((body.nu[5] + 0.201784).abs() < 1e-3, "r = {}", body.nu[5]);
        assert!((2.0 * speed / body.nu[5].abs() - 11.00).abs() < 0.05);
    }

    /// The heading change (rad) each second for `seconds` of a REMUS swimming straight and level at
    /// `speed` with the revolutions that hold it, its rudder put hard over (δ_max, at its rate limit)
    /// at t = 0, the revolutions kept and the depth held; and its speed (m/s) and yaw rate (rad/s) at
    /// the end.
    fn full_rudder(remus: &Remus, speed: f64, seconds: usize) -> (Vec<f64>, f64, f64) {
        let dt = 0.02;
        let mut body = remus
            .initial_body(
                0,
                Vector([0.0, 0.0, -30.0]),
                Vector([speed, 0.0, 0.0]),
                Vector([1.0, 0.0, 0.0]),
            )
            .expect("within the top speed");
        let n = body.act[0];
        let (mut turned, mut last) = (vec![0.0], body.eta[5]);
        let per_second = (1.0 / dt) as usize;
        for k in 1..=seconds * per_second {
            let mut command = Autopilot::new(remus).command(&mut body, [0.0; 3], dt, 3);
            command[0] = n;
            command[1] = remus.spec.delta_max;
            body.act = autopilot::actuate(&remus.spec, &body.act, &command, dt);
            remus.rk4(&mut body.eta, &mut body.nu, &body.act, dt);
            if k % per_second == 0 {
                let total =
                    turned.last().unwrap() + crate::dynamics::wrap(body.eta[5] - last).abs();
                turned.push(total);
                last = body.eta[5];
            }
        }
        (turned, body.nu[0].hypot(body.nu[1]), body.nu[5].abs())
    }

    #[test]
    fn full_rudder_turns_a_slow_remus_on_the_same_circle_but_much_later() {
        // The table of docs/safety.md ("How a REMUS turns"): printed with --nocapture.
        let remus = neutral();
        println!("| speed | 2 s | 4 s | 8 s | 90° after | steady speed | steady rate | radius |");
        let mut rows = Vec::new();
        for speed in [0.3, 0.5, 0.75, 1.0, 1.25, 1.5] {
            let (turned, u, r) = full_rudder(&remus, speed, 300);
            let quarter = turned
                .iter()
                .position(|&x| x >= std::f64::consts::FRAC_PI_2)
                .unwrap();
            println!(
                "| {speed} | {:.1}° | {:.1}° | {:.1}° | {quarter} s | {u:.3} | {:.2}°/s | {:.2} m |",
                turned[2].to_degrees(),
                turned[4].to_degrees(),
                turned[8].to_degrees(),
                r.to_degrees(),
                u / r
            );
            // The steady circle with full rudder is 4.29 m at every speed (the rudder's force and the
            // hull's lift both go as u²), smaller than the 5.23 m of u_max/r_ref.
            assert!((u / r - 4.29).abs() < 0.02, "{speed}: {}", u / r);
            rows.push((turned[4], turned[8]));
        }
        // But the turn takes a distance to start: at 0.5 m/s it has turned less in 8 s (36°) than at
        // 1.5 m/s in 4 s (58°), and the fixed radius's s/R would have turned it 44°.
        assert!(rows[1].1 < rows[5].0, "{rows:?}");
        assert!(rows[1].1 < 8.0 * 0.5 / (remus.u_max / remus.spec.r_ref));
    }

    /// One REMUS (Prestero's, 7 N light) started level at `speed`, 30 m deep, flown for `seconds` through
    /// [`Remus::step`] under the command a velocity-tracking law gives: it drives the guidance's
    /// reference (the commanded velocity) toward `speed` east and `climb` m/s up (world, z up) with a
    /// 2 s time constant, as the swarm's laws do. Returns the world depth z (m), vertical speed (m/s)
    /// and the reference's vertical speed (m/s, what the swarm's law and filter read of it) each second.
    fn fly(speed: f64, climb: f64, seconds: f64) -> Vec<(f64, f64, f64)> {
        let remus = Remus::new(&data_file()).unwrap();
        let dt = 0.05;
        let (mut q, mut p) = (Vector([0.0, 0.0, -30.0]), Vector([speed, 0.0, 0.0]));
        let mut body = remus
            .initial_body(0, q, p, Vector([1.0, 0.0, 0.0]))
            .unwrap();
        let want = Vector([speed, 0.0, climb]);
        let per_second = (1.0 / dt) as usize;
        let mut out = Vec::new();
        for k in 0..(seconds / dt) as usize {
            let u = (want - Remus::commanded_velocity::<3>(&body)) * 0.5;
            remus.step(&mut q, &mut p, &mut body, u, dt);
            if (k + 1) % per_second == 0 {
                out.push((q.0[2], p.0[2], Remus::commanded_velocity::<3>(&body).0[2]));
            }
        }
        out
    }

    #[test]
    fn it_holds_its_depth_in_3d() {
        // Commanded to stay level at the swarm's speeds (0.5 to 1.5 m/s): after the transient it keeps
        // within 1 m of its starting depth. Below about 1.1 m/s the stern planes cannot trim the 7 N
        // of buoyancy: without u_depth it sank about 5 cm/s at 1 m/s.
        for speed in [0.5, 0.9, 1.5] {
            let track = fly(speed, 0.0, 300.0);
            for (t, &(z, _, _)) in track.iter().enumerate().skip(60) {
                assert!(
                    (z + 30.0).abs() < 1.0,
                    "{speed} m/s: z = {z} m at {} s",
                    t + 1
                );
            }
        }
    }

    /// After 40 s its vertical speed is within 0.03 m/s of the command, and its depth within 2 m (the
    /// reference depth's leash) of where the commanded rate would have taken it.
    fn follows(speed: f64, climb: f64) {
        let track = fly(speed, climb, 100.0);
        for (t, &(z, w, _)) in track.iter().enumerate().skip(40) {
            let s = (t + 1) as f64;
            assert!(
                (w - climb).abs() < 0.03,
                "{speed} m/s, climb {climb}: w = {w} m/s at {s} s"
            );
            assert!(
                (z - (-30.0 + climb * s)).abs() < 2.0,
                "{speed} m/s, climb {climb}: z = {z} m at {s} s"
            );
        }
    }

    #[test]
    fn it_climbs_at_the_commanded_rate_in_3d() {
        follows(1.5, 0.3);
        follows(1.5, 0.15);
        // Slower than u_depth its surge is held there, and the stern planes, 2 deg from their limit at
        // its trim, make it climb in a cycle of about 30 s (0 to 0.4 m/s): on average as commanded.
        let track = fly(0.9, 0.15, 200.0);
        let mean = (track[199].0 - track[59].0) / 140.0;
        assert!((mean - 0.15).abs() < 0.04, "w = {mean} m/s");
    }

    #[test]
    fn it_dives_at_the_commanded_rate_in_3d() {
        // Within what it can do: the nose no lower than the pitch at which the propeller holds u_depth
        // against the drag and the 7 N of buoyancy (13.7 deg) caps its steady dive at about 0.19 m/s.
        // Without that bound, told to dive at 0.3 m/s it pitched to the 30 deg limit, slowed to 0.55 m/s
        // (the buoyancy took 3.5 N of the propeller's 4.0 N), its stern planes saturated against the Munk
        // moment and it sank nose down at only 0.12 m/s.
        follows(1.5, -0.15);
        follows(0.9, -0.15);
        let track = fly(1.5, -0.3, 200.0);
        let mean = track[100..].iter().map(|x| x.1).sum::<f64>() / 100.0;
        assert!((-0.2..-0.17).contains(&mean), "w = {mean} m/s");
        // Its reference, what the law and the filter read of it, dives no faster than that either
        // (w_dive = 0.19 m/s): before, it claimed the 0.5 m/s of w_max, which the vehicle never made.
        for &(_, w, w_r) in &track[100..] {
            assert!(w_r >= -0.19 - 1e-12, "w_r = {w_r} m/s");
            assert!((w - w_r).abs() < 0.03, "w = {w} m/s, w_r = {w_r} m/s");
        }
    }

    #[test]
    fn the_unforced_undamped_body_keeps_its_kinetic_energy() {
        // Rigid body and added mass with their Coriolis matrices, nothing else: ½ νᵀ M ν is constant.
        let mut spec = data_file();
        for x in [
            &mut spec.Y_uv,
            &mut spec.Y_ur,
            &mut spec.Z_uw,
            &mut spec.Z_uq,
            &mut spec.M_uw,
            &mut spec.M_uq,
            &mut spec.N_uv,
            &mut spec.N_ur,
            &mut spec.X_uu,
            &mut spec.Y_vv,
            &mut spec.Y_rr,
            &mut spec.Z_ww,
            &mut spec.Z_qq,
            &mut spec.K_pp,
            &mut spec.M_ww,
            &mut spec.M_qq,
            &mut spec.N_vv,
            &mut spec.N_rr,
            &mut spec.X_u,
            &mut spec.Y_v,
            &mut spec.Z_w,
            &mut spec.K_p,
            &mut spec.M_q,
            &mut spec.N_r,
        ] {
            *x = 0.0;
        }
        spec.X_uu = -1e-300; // the range check wants drag; this much changes nothing
        let mut remus = Remus::new(&spec).unwrap();
        // Prestero's lift includes the Munk parts, which C_A carries: take them out too.
        remus.lift = [0.0; 8];
        let (mut eta, mut nu) = ([0.0; 6], [1.2, -0.4, 0.3, 0.8, -0.5, 0.6]);
        let act = [0.0; 3];
        // No weight, no buoyancy, no propeller: the forces are the Coriolis terms alone.
        remus.spec.W = 0.0;
        remus.spec.B = 0.0;
        let start = remus.kinetic_energy(&nu);
        for _ in 0..5000 {
            remus.rk4(&mut eta, &mut nu, &act, 0.002);
        }
        let end = remus.kinetic_energy(&nu);
        assert!((end - start).abs() < 1e-9 * start, "{start} -> {end}");
        // And the Coriolis power νᵀ C(ν) ν is zero to rounding at any ν.
        let power: f64 = coriolis(&remus.rigid, &nu)
            .iter()
            .zip(&nu)
            .map(|(c, v)| c * v)
            .sum::<f64>()
            + coriolis(&remus.added, &nu)
                .iter()
                .zip(&nu)
                .map(|(c, v)| c * v)
                .sum::<f64>();
        assert!(power.abs() < 1e-12, "{power}");
    }

    #[test]
    fn bad_parameters_are_refused_by_name() {
        let mut spec = data_file();
        spec.X_uu = 1.0;
        let err = Remus::new(&spec).unwrap_err().to_string();
        assert!(err.contains("vehicle.X_uu"), "{err}");
        let mut spec = data_file();
        spec.N_vdot = 0.0;
        let err = Remus::new(&spec).unwrap_err().to_string();
        assert!(err.contains("vehicle.N_vdot"), "{err}");
        let mut spec = data_file();
        spec.delta_max = f64::NAN;
        let err = Remus::new(&spec).unwrap_err().to_string();
        assert!(err.contains("vehicle.delta_max"), "{err}");
    }
}
