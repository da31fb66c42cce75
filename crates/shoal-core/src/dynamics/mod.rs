//! Vehicle models: how the commanded acceleration u moves an AUV. One file per model:
//!
//! - `point.rs`: the point models, integrated by semi-implicit Euler (the new velocity first, then the
//!   position with it):
//!   - the double integrator `q̇ = p`, `ṗ = u` (paper Eq. 2), with an optional acceleration limit (a longer
//!     command is shortened, its direction kept) and speed limit (likewise for the velocity).
//!   - a surge-yaw AUV (surge-yaw-heave in 3-D): it moves along its heading ψ at a surge speed
//!     0 ≤ s ≤ v_max (it cannot go backwards), turns at |ψ̇| ≤ turn_rate_max and, in 3-D, climbs or dives
//!     at |ż| ≤ depth_rate_max, with |ṡ|, |z̈| ≤ a_max. Each step it tracks the commanded acceleration as
//!     well as it can: it aims at the velocity the double integrator would reach, `v = p + u dt`, by turning
//!     toward v's horizontal direction, then changing its surge speed toward v's component along the new
//!     heading and its vertical speed toward v's, each within its limits. For a small turn this is the
//!     command split into its tangential part (surge) and normal part (turn, s ψ̇ = u_⊥).
//! - `remus/`: the REMUS 100 in six degrees of freedom (`model.rs`: Prestero's coefficients in Fossen's
//!   form, integrated by Runge–Kutta; `autopilot.rs`: its guidance and autopilots, which turn u into
//!   revolutions and fin angles).
//!
//! Every model moves each agent on its own, so the loops split across threads through
//! [`crate::parallel`] and give the same bits for any thread count.

mod point;
pub mod remus;

pub use remus::{Body, Remus, Remus100Spec};

use crate::error::{positive, Error, Result};
use crate::parallel;
use crate::safety::{Capability, Heading};
use crate::vector::Vector;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};
use std::f64::consts::{PI, TAU};

/// A vehicle model as written in a world description: `{"type": "surge_yaw", "v_max": ..., ...}`.
#[derive(Clone, Debug, Deserialize, JsonSchema, Serialize, PartialEq)]
#[serde(tag = "type", rename_all = "snake_case")]
pub enum VehicleSpec {
    DoubleIntegrator(DoubleIntegrator),
    SurgeYaw(SurgeYaw),
    Remus100(Box<Remus100Spec>),
}

impl VehicleSpec {
    /// A vehicle table alone, as JSON.
    pub fn from_json(text: &str) -> Result<Self> {
        serde_json::from_str(text).map_err(|e| Error::Parse(e.to_string()))
    }
}

impl Default for VehicleSpec {
    fn default() -> Self {
        VehicleSpec::DoubleIntegrator(DoubleIntegrator::default())
    }
}

/// The paper's point mass `q̇ = p`, `ṗ = u`, optionally limited.
#[derive(Clone, Debug, Default, Deserialize, JsonSchema, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct DoubleIntegrator {
    /// Speed limit ‖p‖ ≤ v_max (m/s), > 0; absent: none. (The world's own `v_max` is the same limit.)
    #[serde(default)]
    pub v_max: Option<f64>,
    /// Acceleration limit ‖u‖ ≤ a_max (m/s²), > 0: a longer command is shortened; absent: none.
    #[serde(default)]
    pub a_max: Option<f64>,
}

/// A torpedo-shaped AUV that swims along its heading.
#[derive(Clone, Debug, Deserialize, JsonSchema, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SurgeYaw {
    /// Maximum surge speed (m/s), > 0; the surge speed stays in [0, v_max].
    pub v_max: f64,
    /// Maximum surge acceleration, and vertical acceleration in 3-D (m/s²), > 0.
    pub a_max: f64,
    /// Maximum turn rate |ψ̇| (rad/s), > 0.
    pub turn_rate_max: f64,
    /// Maximum depth rate |ż| (m/s), > 0; 3-D only, and needed there.
    #[serde(default)]
    pub depth_rate_max: Option<f64>,
}

/// The compiled vehicle model.
#[derive(Clone, Debug, PartialEq)]
pub enum Vehicle {
    DoubleIntegrator {
        v_max: Option<f64>,
        a_max: Option<f64>,
    },
    SurgeYaw {
        v_max: f64,
        a_max: f64,
        turn_rate_max: f64,
        /// +∞ in 2-D.
        depth_rate_max: f64,
    },
    /// The REMUS 100 in six degrees of freedom; its state beyond q and p is a [`Body`] per agent.
    Remus100(Box<Remus>),
    /// A point without dynamics, flown as RVO2 flies its agents: it takes the velocity its command
    /// reaches in one step, p + u·dt, and moves by it, both in single precision as RVO2 holds them.
    /// The world makes a double integrator without an acceleration limit one under ORCA (see
    /// the control law `orca`); it is never written.
    Kinematic { v_max: Option<f64> },
}

impl Vehicle {
    /// Validates a vehicle of dimension `dim`; `legacy_v_max` is the world's own speed limit, which only a
    /// double integrator without `v_max` takes.
    pub fn new(spec: &VehicleSpec, dim: usize, legacy_v_max: Option<f64>) -> Result<Self> {
        match spec {
            VehicleSpec::DoubleIntegrator(d) => {
                if let (Some(v), Some(_)) = (d.v_max, legacy_v_max) {
                    return Err(Error::invalid(
                        "vehicle.v_max",
                        v,
                        "the world's v_max is set too: give the speed limit once",
                    ));
                }
                let v_max = d.v_max.or(legacy_v_max);
                if let Some(v) = v_max {
                    let key = if d.v_max.is_some() {
                        "vehicle.v_max"
                    } else {
                        "v_max"
                    };
                    positive(key, v, "m/s")?;
                }
                if let Some(a) = d.a_max {
                    positive("vehicle.a_max", a, "m/s²")?;
                }
                Ok(Vehicle::DoubleIntegrator {
                    v_max,
                    a_max: d.a_max,
                })
            }
            VehicleSpec::SurgeYaw(s) => {
                if let Some(v) = legacy_v_max {
                    return Err(Error::invalid(
                        "v_max",
                        v,
                        "is the double integrator's speed limit: a surge-yaw vehicle takes vehicle.v_max",
                    ));
                }
                let depth_rate_max = match (dim, s.depth_rate_max) {
                    (3, Some(w)) => positive("vehicle.depth_rate_max", w, "m/s")?,
                    (3, None) => {
                        return Err(Error::invalid(
                            "vehicle.depth_rate_max",
                            "none",
                            "is needed in 3-D: the maximum depth rate (m/s)",
                        ))
                    }
                    (_, Some(w)) => {
                        return Err(Error::invalid(
                            "vehicle.depth_rate_max",
                            w,
                            "applies in 3-D only (dim = 2)",
                        ))
                    }
                    (_, None) => f64::INFINITY,
                };
                Ok(Vehicle::SurgeYaw {
                    v_max: positive("vehicle.v_max", s.v_max, "m/s")?,
                    a_max: positive("vehicle.a_max", s.a_max, "m/s²")?,
                    turn_rate_max: positive("vehicle.turn_rate_max", s.turn_rate_max, "rad/s")?,
                    depth_rate_max,
                })
            }
            VehicleSpec::Remus100(r) => {
                if let Some(v) = legacy_v_max {
                    return Err(Error::invalid(
                        "v_max",
                        v,
                        "is the double integrator's speed limit: a REMUS 100's top speed comes from vehicle.n_max",
                    ));
                }
                Ok(Vehicle::Remus100(Box::new(Remus::new(r)?)))
            }
        }
    }

    /// What the vehicle can do, as the safety filter counts on it (see [`Capability`]):
    ///
    /// - a double integrator brakes at its a_max (any rate without one), in any direction, at once;
    /// - a surge-yaw vehicle brakes at its a_max along its heading, turns at turn_rate_max at any speed
    ///   (on the spot too, as its model does), climbs within a_max and depth_rate_max, at once;
    /// - a REMUS 100 brakes and turns as its guidance's reference does (a_ref, r_ref, within its top
    ///   speed u_max and, vertically, the slower of its climb w_max and its dive w_dive), its fins
    ///   turning it only as it moves: its smallest turning radius is u_max/r_ref, below u_max its turn
    ///   rate falls with its speed (the rudder's force goes as u²), and below steerage way u_fin it
    ///   cannot steer at all (Prestero's hull is directionally unstable: slower, its heading wanders
    ///   whatever its rudder does); its braking starts after the propeller's lag T_n.
    pub fn capability(&self, dim: usize) -> Capability {
        match self {
            &Vehicle::DoubleIntegrator { v_max, a_max } => Capability {
                braking: a_max.unwrap_or(f64::INFINITY),
                a_max: a_max.unwrap_or(f64::INFINITY),
                v_max,
                lag: 0.0,
                heading: None,
            },
            &Vehicle::Kinematic { v_max } => {
                Vehicle::DoubleIntegrator { v_max, a_max: None }.capability(dim)
            }
            &Vehicle::SurgeYaw {
                v_max,
                a_max,
                turn_rate_max,
                depth_rate_max,
            } => Capability {
                braking: a_max,
                a_max: f64::INFINITY,
                v_max: Some(v_max),
                lag: 0.0,
                heading: Some(Heading {
                    surge: a_max,
                    turn_rate: turn_rate_max,
                    radius: 0.0,
                    steerage: 0.0,
                    loiter: 0.0,
                    climb: a_max,
                    climb_rate: depth_rate_max,
                    astern: 0.0,
                }),
            },
            Vehicle::Remus100(remus) => {
                let v = &remus.spec;
                Capability {
                    braking: v.a_ref,
                    a_max: f64::INFINITY,
                    v_max: Some(remus.u_max),
                    lag: v.T_n,
                    heading: Some(Heading {
                        surge: v.a_ref,
                        turn_rate: v.r_ref,
                        radius: remus.u_max / v.r_ref,
                        steerage: 0.0,
                        // In 3-D no slower than it holds its depth (u_depth, see the autopilot).
                        loiter: if dim == 3 {
                            v.u_fin.max(v.u_depth)
                        } else {
                            v.u_fin
                        },
                        climb: v.a_ref,
                        // The slower of its climb and its dive: the filter's box is symmetric.
                        climb_rate: v.w_max.min(v.w_dive),
                        // Its guidance backs it at up to u_astern, the propeller reversed.
                        astern: v.u_astern,
                    }),
                }
            }
        }
    }

    /// The state a swarm starting at `q`, `p` needs beyond them: the surge-yaw vehicles' headings and the
    /// REMUS vehicles' bodies (each empty for the other models). Refuses a start faster than the
    /// vehicle's limits.
    pub fn initial_state<const D: usize>(
        &self,
        q: &[Vector<D>],
        p: &[Vector<D>],
        target: Vector<D>,
    ) -> Result<(Vec<f64>, Vec<Body>)> {
        if let Vehicle::Remus100(remus) = self {
            let bodies = q
                .iter()
                .zip(p)
                .enumerate()
                .map(|(i, (&qi, &pi))| remus.initial_body(i, qi, pi, target - qi))
                .collect::<Result<Vec<_>>>()?;
            return Ok((Vec::new(), bodies));
        }
        Ok((self.initial_headings(q, p, target)?, Vec::new()))
    }

    /// Headings (rad, in [−π, π)) of a swarm starting at `q`, `p`: along each horizontal velocity, or
    /// toward the target where that is zero (0 at the target). Refuses, for a surge-yaw vehicle, a start
    /// faster than its limits.
    pub fn initial_headings<const D: usize>(
        &self,
        q: &[Vector<D>],
        p: &[Vector<D>],
        target: Vector<D>,
    ) -> Result<Vec<f64>> {
        let Vehicle::SurgeYaw {
            v_max,
            depth_rate_max,
            ..
        } = *self
        else {
            return Ok(Vec::new());
        };
        q.iter()
            .zip(p)
            .enumerate()
            .map(|(i, (qi, pi))| {
                let surge = pi.0[0].hypot(pi.0[1]);
                let climb = if D == 3 { pi.0[2].abs() } else { 0.0 };
                if surge > v_max || climb > depth_rate_max {
                    let vertical = if D == 3 {
                        format!(", |vz| ≤ {depth_rate_max} m/s")
                    } else {
                        String::new()
                    };
                    return Err(Error::invalid(
                        format!("agents.velocities[{i}]"),
                        format!("{:?}", pi.0),
                        format!("exceeds the vehicle's limits (horizontal speed ≤ {v_max} m/s{vertical})"),
                    ));
                }
                let toward = target - *qi;
                Ok(if surge > 0.0 {
                    pi.0[1].atan2(pi.0[0])
                } else {
                    toward.0[1].atan2(toward.0[0])
                })
            })
            .collect()
    }

    /// One step of every agent: the velocities `p` and positions `q` after applying the commands `u` for
    /// dt (s); `heading` (rad) is the surge-yaw vehicles' state and `body` the REMUS vehicles' (each empty
    /// for the other models).
    pub fn step<const D: usize>(
        &self,
        q: &mut [Vector<D>],
        p: &mut [Vector<D>],
        heading: &mut [f64],
        body: &mut [Body],
        u: &[Vector<D>],
        dt: f64,
    ) {
        match self {
            &Vehicle::DoubleIntegrator { v_max, a_max } => {
                parallel::for_each_pair_mut(q, p, 256, |i, qi, pi| {
                    point::double_integrator(qi, pi, u[i], dt, v_max, a_max)
                });
            }
            &Vehicle::SurgeYaw {
                v_max,
                a_max,
                turn_rate_max,
                depth_rate_max,
            } => {
                let limits = point::SurgeYawLimits {
                    v_max,
                    a_max,
                    turn_rate_max,
                    depth_rate_max,
                };
                parallel::for_each_triple_mut(q, p, heading, 256, |i, qi, pi, psi| {
                    point::surge_yaw(qi, pi, psi, u[i], dt, &limits)
                });
            }
            Vehicle::Remus100(remus) => {
                parallel::for_each_triple_mut(q, p, body, 16, |i, qi, pi, bi| {
                    remus.step(qi, pi, bi, u[i], dt)
                });
            }
            Vehicle::Kinematic { .. } => {
                parallel::for_each_pair_mut(q, p, 256, |i, qi, pi| {
                    point::kinematic(qi, pi, u[i], dt)
                });
            }
        }
    }

    /// This vehicle as flown under a law that sets each velocity as RVO2 does (ORCA with τ_v = dt): a
    /// double integrator without an acceleration limit becomes [`Vehicle::Kinematic`]; any other
    /// keeps its own dynamics.
    pub fn flown_by_velocity(self) -> Self {
        match self {
            Vehicle::DoubleIntegrator { v_max, a_max: None } => Vehicle::Kinematic { v_max },
            other => other,
        }
    }
}

/// The velocities (m/s, through the water) a safety filter reckons with, from each vehicle's velocity
/// `p` and `body`: (where each is going, whose stopping path bounds it; what each command acts on). A
/// REMUS's are its own velocity at least at its reference's speed, and its guidance's reference (see
/// [`Remus::moving_velocity`], [`Remus::commanded_velocity`]), written into `moving` and `commanded`;
/// the other models' commands act on p itself, which is both.
pub fn filter_velocities<'a, const D: usize>(
    vehicle: &Vehicle,
    p: &'a [Vector<D>],
    body: &[Body],
    moving: &'a mut Vec<Vector<D>>,
    commanded: &'a mut Vec<Vector<D>>,
) -> (&'a [Vector<D>], &'a [Vector<D>]) {
    if !matches!(vehicle, Vehicle::Remus100(_)) {
        return (p, p);
    }
    moving.clear();
    moving.extend(
        body.iter()
            .zip(p)
            .map(|(b, &pi)| Remus::moving_velocity(b, pi)),
    );
    commanded.clear();
    commanded.extend(body.iter().map(Remus::commanded_velocity));
    (moving, commanded)
}

/// Agent i's heading in the world (rad, from +x toward +y) from a swarm's `heading` (surge-yaw vehicles)
/// or `body` (REMUS vehicles, whose heading in Fossen's frame is its opposite); 0 for a point mass.
pub fn heading_of(heading: &[f64], body: &[Body], i: usize) -> f64 {
    match (heading.get(i), body.get(i)) {
        (Some(&psi), _) => psi,
        (None, Some(b)) => -b.eta[5],
        (None, None) => 0.0,
    }
}

/// An angle (rad) in [−π, π).
#[inline]
pub(crate) fn wrap(angle: f64) -> f64 {
    angle - TAU * ((angle + PI) / TAU).floor()
}
