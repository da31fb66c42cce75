//! Safety: what a safe run keeps (a separation between AUVs, a clearance from obstacle surfaces) and
//! the filter that keeps it: the closest acceleration to the control law's that satisfies a control
//! barrier function for every neighbour and obstacle (docs/safety.md).
//!
//! For the double integrator `q̇ = p, ṗ = u` a distance has relative degree 2, so each barrier asks
//! where the AUVs would go if they braked now, each at α against its own velocity (along a straight
//! stopping path; a backup policy in the sense of Gurriet et al. and of Wang, Ames & Egerstedt,
//! IEEE T-RO 33(3), 2017):
//!
//!   h_ij = min over τ ≥ 0 of ‖x_i(τ) − x_j(τ)‖ − D_s      (two AUVs braking stay D_s apart),
//!   h_k  = min over its stopping path of δ_k − D_c          (an AUV braking keeps D_c from obstacle k).
//!
//! Braking never brings these closest approaches nearer, so with the condition ḣ ≥ −γh measured from
//! braking — AUV i asks `∂h/∂p_i · (u_i − b_i) ≥ −½(γh + ḣ_b)`, b_i its braking and ḣ_b ≥ 0 the rate if
//! both braked, and the same of the whole slack for an obstacle — braking meets every constraint of
//! every AUV at once: each AUV's program is feasible whatever its neighbours do, and the pair's two
//! halves add up to the pair's condition. A moving obstacle has the one-dimensional barrier
//! `√(2α(δ − D_c)) + n̂·(p − v_k)` instead, without that guarantee. With a speed limit,
//! `p·u ≤ γ(v_max² − ‖p‖²)/2`; the accelerations allowed are those of the vehicle (‖u‖ ≤ a_max).
//! [`crate::lp`] solves each program exactly; when it is infeasible (a state already inside a required
//! distance, or the time step's error), the neighbour constraints give way first (see
//! [`crate::lp::Outcome`]), and the measures count it.
//!
//! **The vehicle that flies** ([`Capability`]). The accelerations allowed are those the vehicle can
//! have at its present state: a point mass's ball, or, for a vehicle that swims along its heading, a
//! box in its own frame (its surge limits along its course, never backwards, its turn limit across it,
//! which a vehicle whose fins turn it only as it moves loses as it slows, and in 3-D its climb limits).
//! Its stopping path is its own braking manoeuvre: it keeps its velocity for its actuators' lag, then
//! brakes along its course at the braking it can hold.
//!
//! **The water that flows.** Positions are over the ground, so every barrier is written in the ground
//! frame: each AUV's velocity over the ground, through the water plus the current where it is, and its
//! backup is braking over the ground (swimming against the current as it stops), the nearest it can
//! have of it. The vehicle's own limits (its top speed, its box) are on its velocity through the water.

use crate::error::{positive, Error, Result, Table};
use crate::lp::{self, HalfSpace, Outcome};
use crate::obstacles::{Geometry, Obstacle};
use crate::vector::Vector;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};
use stopping::Stopping;

mod capability;
mod stopping;

pub use capability::{Achievable, Capability, Heading};

/// The `[safety]` table of a world description.
#[derive(Clone, Debug, Deserialize, JsonSchema, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SafetySpec {
    /// Required distance between two AUVs' centres (m), > 0: closer is a collision.
    pub separation: f64,
    /// Required distance from an AUV's centre to an obstacle's surface (m), ≥ 0: closer is a collision.
    pub clearance: f64,
    /// The safety filter; absent: off (the control law's accelerations are applied as they are).
    #[serde(default)]
    pub filter: Option<FilterSpec>,
}

/// The safety filter's parameters.
#[derive(Clone, Debug, Deserialize, JsonSchema, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct FilterSpec {
    /// Braking α (m/s²), > 0: the deceleration the barriers count on each AUV having; at most the
    /// vehicle's a_max when it has one. Larger: AUVs may approach faster and closer.
    pub braking: f64,
    /// Barrier gain γ (1/s), > 0: how fast an AUV may use up its margin to a boundary (ḣ ≥ −γh).
    /// Larger: less conservative, closer to the discretisation's limits.
    pub gain: f64,
    /// Extra distance (m), ≥ 0, the filter keeps beyond the required separation and clearance, for the
    /// integration step and, with acoustic links, the uncertainty of the states heard.
    pub margin: f64,
    /// How far (m), > 0, beyond the required distance an AUV looks for neighbours and obstacles; at
    /// least v_max²/α when the vehicle has a top speed (two AUVs closing at it stop within that). The
    /// filter keeps every AUV slow enough, √(α·lookahead), to stop within what it sees.
    pub lookahead: f64,
    /// How far (m), > 0, beyond the required separation the closest approach of two AUVs' stopping
    /// paths comes before their barrier acts (at least what they can close in one step). Smaller: the
    /// filter acts later and costs less; it stays safe, since braking always meets the barrier.
    #[serde(default = "default_activation")]
    pub activation: f64,
    /// The angle (rad), in [0, π/2], by which an AUV the filter blocks (takes more than half of its
    /// wanted acceleration away) steers to its right instead (clockwise seen from above): all keeping
    /// to the right, a crowd that would lock turns into a roundabout. 0: never.
    #[serde(default)]
    pub turn: f64,
    /// For a vehicle that swims along its heading: the largest speed (m/s), > 0, its command is shaped
    /// to (a speed governor: the law may ask less, never more). Absent: none.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cruise: Option<f64>,
    /// For a vehicle that swims along its heading: whether its command is shaped to come to rest near its
    /// goal and stay (a torpedo cannot hover in a crowd): one that turns on the spot no faster over the
    /// ground than it can stop before its goal, the law placing it about the goal; one that cannot rest
    /// (its fins turn it only as it moves) loiters instead on its slot of a [`Ring`] once within the
    /// safe area, or, where the ring does not fit, rests within the target's settling region or half
    /// its safe area, whichever is larger. Default false.
    #[serde(default)]
    pub hold: bool,
}

fn default_activation() -> f64 {
    3.0
}

impl SafetySpec {
    pub fn validate(&self) -> Result<()> {
        positive("safety.separation", self.separation, "m")?;
        Table("safety").at_least("clearance", self.clearance, 0.0)?;
        if let Some(f) = &self.filter {
            let t = Table("safety.filter");
            t.positive("braking", f.braking)?;
            t.positive("gain", f.gain)?;
            t.at_least("margin", f.margin, 0.0)?;
            t.positive("lookahead", f.lookahead)?;
            t.positive("activation", f.activation)?;
            if !(0.0..=std::f64::consts::FRAC_PI_2).contains(&f.turn) {
                return Err(t.invalid("turn", f.turn, "must be in [0, π/2] rad"));
            }
            if let Some(v) = f.cruise {
                t.positive("cruise", v)?;
            }
        }
        Ok(())
    }
}

/// What the filter did to one AUV's control at one step.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Intervention {
    /// The control law's acceleration was kept.
    #[default]
    None,
    /// It was changed, and every constraint holds.
    Adjusted,
    /// The neighbour constraints could not all hold with the obstacle and speed constraints: they gave
    /// way by the smallest common slack.
    NeighboursRelaxed,
    /// The obstacle and speed constraints could not all hold: every constraint gave way.
    AllRelaxed,
}

/// A neighbour as the filter sees it: its position (m) and velocity (m/s; through the water as heard,
/// over the ground once the filter has added the current), and how much farther (m) to keep from it for
/// the uncertainty of what is known of it.
#[derive(Clone, Copy, Debug)]
pub struct Seen<const D: usize> {
    pub q: Vector<D>,
    pub p: Vector<D>,
    pub uncertainty: f64,
}

/// A velocity (m/s, over the ground) as a pair's bounds read it, with its square and its norm (and
/// the norm's inverse, 0 at rest), computed once for all of an AUV's pairs.
#[derive(Clone, Copy, Debug)]
struct Moving<const D: usize> {
    p: Vector<D>,
    v2: f64,
    speed: f64,
    inverse: f64,
}

impl<const D: usize> Moving<D> {
    fn new(p: Vector<D>) -> Self {
        let v2 = p.norm_squared();
        Self::of(p, v2, v2.sqrt())
    }

    fn of(p: Vector<D>, v2: f64, speed: f64) -> Self {
        Moving {
            p,
            v2,
            speed,
            inverse: if speed > 0.0 { 1.0 / speed } else { 0.0 },
        }
    }

    /// The square and the norm of the faster of two (its velocity this one's: only the speed is read).
    fn faster(self, other: Self) -> Self {
        Self::of(self.p, self.v2.max(other.v2), self.speed.max(other.speed))
    }
}

/// An AUV's velocity as [`Filter::surely_stop_apart`] reads it: with the stopping distances of the pair
/// as `base + slope·‖p_j‖²` (m, with m²/s² for ‖p_j‖²).
#[derive(Clone, Copy, Debug)]
struct Envelope<const D: usize> {
    moving: Moving<D>,
    base: f64,
    slope: f64,
}

/// The relative margin by which a test without roots ([`Filter::surely_stop_apart`]) stays on the safe
/// side of the test it stands for: far beyond the rounding of either (a few times 1.1e-16).
const SURE: f64 = 1e-12;

/// The AUV being filtered, as it knows itself: its position (m), its velocity through the water (m/s),
/// the velocity its command acts on (m/s, through the water: p itself, or a REMUS's guidance
/// reference), the current where it is (m/s, zero in still water), its heading (rad, from +x toward +y:
/// what a torpedo at rest is pointed along) and the uncertainty of its position (m).
#[derive(Clone, Copy, Debug)]
pub struct Own<const D: usize> {
    pub q: Vector<D>,
    pub p: Vector<D>,
    pub command: Vector<D>,
    pub drift: Vector<D>,
    pub heading: f64,
    pub uncertainty: f64,
    /// How far (m) it is from where it must be able to stop near its goal (≤ 0: there): its goal for a
    /// vehicle that turns on the spot, the edge of its resting region for one that cannot rest.
    pub rest: f64,
    /// The velocity over the ground (m/s) it loiters at, once arrived, when it cannot rest (see
    /// [`Ring`]); None: on its way, or a vehicle that can rest.
    pub loiter: Option<Vector<D>>,
}

impl<const D: usize> Own<D> {
    /// The speed (m/s) over the ground of the velocity its command acts on, and its course (a unit
    /// vector; along its heading at rest, where a torpedo is pointed).
    fn course(&self) -> (f64, Vector<D>) {
        // In a current its speed and course are over the ground.
        let v = if self.drift == Vector::ZERO {
            self.command
        } else {
            self.command + self.drift
        };
        self.speed_and_course(v)
    }

    /// The speed (m/s) and course (a unit vector; along its heading at rest) of velocity `v`.
    fn speed_and_course(&self, v: Vector<D>) -> (f64, Vector<D>) {
        let speed = v.norm();
        let course = if speed > 0.0 {
            v * (1.0 / speed)
        } else {
            let mut h = Vector::ZERO;
            (h.0[0], h.0[1]) = (self.heading.cos(), self.heading.sin());
            h
        };
        (speed, course)
    }

    /// Its velocity the command acts on through the water: that velocity's speed (m/s) and course (a
    /// unit vector; along its heading at rest). Its fins steer it through the water, so its steerage
    /// way is reckoned here, not over the ground: one at rest in a current drifts with it, pointed
    /// wherever it is pointed.
    fn through_water(&self) -> (f64, Vector<D>) {
        self.speed_and_course(self.command)
    }

    /// The angle (rad, in [0, π]) between its heading and the way the current comes from (in the
    /// horizontal): what it must turn through to face the current; 0 in still water.
    fn off_the_current(&self) -> f64 {
        let (x, y) = (-self.drift.0[0], -self.drift.0[1]);
        let r = x.hypot(y);
        if r == 0.0 {
            return 0.0;
        }
        let (sin, cos) = self.heading.sin_cos();
        ((cos * x + sin * y) / r).clamp(-1.0, 1.0).acos()
    }

    /// The speed (m/s) of the velocity its command acts on along its heading: < 0 backing.
    fn ahead(&self) -> f64 {
        self.command.0[0] * self.heading.cos() + self.command.0[1] * self.heading.sin()
    }
}

/// Where the vehicles that cannot rest (their fins turn them only as they move) loiter once arrived: one
/// circle about their goal, all flying it counter-clockwise (seen from above) at the same speed, so
/// that, once on it, they keep the spacing they joined it with by construction (the filter keeps it as
/// they join). Its radius is at least twice the vehicle's tightest turn (half its turning left to hold
/// the circle) and what gives every vehicle 2·D_s of it, more where the safe area has room
/// ([`Filter::ring`]); its speed the vehicle's
/// loiter speed (its steerage way; in 3-D no slower than it holds its depth). Two vehicles on it keep their chord apart, and their stopping paths (straight on along
/// the tangents) only move apart, so the pair barriers between them hold by construction too.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ring {
    /// Radius (m), speed (m/s, over the ground) and how many slots.
    pub radius: f64,
    pub speed: f64,
    /// The speed (m/s) at which a vehicle closes on its slot: the ring's, or its loiter speed where
    /// the ring stands still (in a current).
    pub close: f64,
    pub count: usize,
    /// How far beyond the ring (m) a joining vehicle counts as outside it (the separation kept), and
    /// the farthest from the centre (m) it circles while it waits for its slot (the safe area's edge
    /// less the separation).
    pub lane: f64,
    pub outer: f64,
}

impl Ring {
    /// The velocity over the ground (m/s) at which vehicle `index` at `q` (m) closes on its slot on the
    /// ring about `centre` (m) at time `t` (s): the slot at angle 2π·index/count + ωt (ω = speed/radius,
    /// in the horizontal plane through `centre`) moves at the ring's speed, and the vehicle closes on
    /// it at the rate ω, no faster than `most` (m/s), in 3-D closing on the centre's depth at that rate
    /// too, no faster than the ring's speed.
    pub fn aim<const D: usize>(
        &self,
        centre: Vector<D>,
        q: Vector<D>,
        index: usize,
        t: f64,
        most: f64,
    ) -> Vector<D> {
        let rate = self.speed / self.radius;
        let angle = std::f64::consts::TAU * (index % self.count) as f64 / self.count as f64
            + (rate * t) % std::f64::consts::TAU;
        let closing = self.close / self.radius;
        let (sin, cos) = angle.sin_cos();
        let (mut slot, mut v) = (centre, Vector::ZERO);
        slot.0[0] += self.radius * cos;
        slot.0[1] += self.radius * sin;
        (v.0[0], v.0[1]) = (-self.speed * sin, self.speed * cos);
        let mut aim = self
            .join(centre, q, angle, most)
            .unwrap_or_else(|| v + (slot - q) * closing);
        if D == 3 {
            aim.0[2] = aim.0[2].clamp(-self.close, self.close);
        }
        let speed = aim.norm();
        if speed > most {
            aim * (most / speed)
        } else {
            aim
        }
    }
}

impl Ring {
    /// A vehicle outside the ring joins it along the flow, as traffic merges, never straight inward:
    /// on a spiral counter-clockwise about the centre whose inward speed is half its speed along the
    /// ring (26.6° off the ring's flow), timed to reach the ring as its slot (at `angle`, rad) comes
    /// abreast. On that spiral from distance r it turns through 2·ln(r / radius) about the centre, and
    /// the slot, at ω, through what it lacks of that (mod 2π), in the time the spiral takes: the speed
    /// along the ring that fits, at least the ring's speed and at most `most` (m/s) in all. Where
    /// that is slower than the ring's speed (its slot far behind) and it is beyond the lane (the
    /// separation kept outside the ring), it circles the centre counter-clockwise at the ring's speed
    /// and at its own distance (at most `outer`) while the slot catches up; behind its slot by up to
    /// half a slot's spacing it merges as fast as it may. None (within a quarter of the lane of the
    /// ring, or inside it): it closes on its slot.
    fn join<const D: usize>(
        &self,
        centre: Vector<D>,
        q: Vector<D>,
        angle: f64,
        most: f64,
    ) -> Option<Vector<D>> {
        use std::f64::consts::{PI, TAU};
        // Speed along the ring over speed inward, on the spiral.
        const ALONG: f64 = 2.0;
        let (x, y) = (q.0[0] - centre.0[0], q.0[1] - centre.0[1]);
        let r = x.hypot(y);
        // A ring that stands still is joined straight: its slots do not come round.
        if r <= self.radius + 0.25 * self.lane || self.speed <= 0.0 {
            return None;
        }
        let off = (angle - y.atan2(x) + PI).rem_euclid(TAU) - PI;
        // What the slot must turn through (rad) while the vehicle spirals to the ring.
        let lacks = (ALONG * (r / self.radius).ln() - off + PI).rem_euclid(TAU) - PI;
        let slot_turns = if lacks < -PI / self.count as f64 {
            lacks + TAU
        } else {
            lacks.max(0.0)
        };
        let rate = self.speed / self.radius;
        let fastest = most / (1.0 + 1.0 / (ALONG * ALONG)).sqrt();
        let fits = ALONG * rate * (r - self.radius) / slot_turns;
        let (cos, sin) = (x / r, y / r);
        let (along, inward) = if fits >= self.speed || r <= self.radius + self.lane {
            let along = fits.clamp(self.speed, fastest.max(self.speed));
            (along, -along / ALONG)
        } else {
            (self.speed, (r.min(self.outer) - r) * self.speed / r)
        };
        let mut v = Vector::ZERO;
        v.0[0] = -along * sin + inward * cos;
        v.0[1] = along * cos + inward * sin;
        if D == 3 {
            v.0[2] = (centre.0[2] - q.0[2]) * self.speed / self.radius;
        }
        Some(v)
    }
}

/// The compiled safety filter of a world.
#[derive(Clone, Debug)]
pub struct Filter {
    separation: f64,
    clearance: f64,
    braking: f64,
    /// 1/α (s²/m), for the bounds that take no division.
    inverse_braking: f64,
    gain: f64,
    /// The gain (1/s) of the pair and fixed-obstacle barriers: γ, at most 1/(e·lag) for a vehicle
    /// whose braking starts a lag after its command (see [`Filter::new`]).
    barrier_gain: f64,
    lookahead: f64,
    turn: f64,
    /// What the vehicle can do.
    vehicle: Capability,
    /// A torpedo's speed governor (m/s, +∞: none) and whether it rests once arrived.
    cruise: f64,
    hold: bool,
    /// ‖p + c‖ ≤ v_sight: the speed over the ground at which an AUV can stop within its lookahead.
    v_sight: f64,
    /// The time step (s): within one, an acceleration also moves the AUV by ½u·dt².
    dt: f64,
    /// How far (m) beyond the required separation the closest approach of two AUVs' stopping paths
    /// must come before their barrier acts: the spec's, at least what they can close in one step.
    activation: f64,
}

impl Filter {
    /// The filter of `spec` for a vehicle that can do `vehicle`, integrated with time step `dt` (s);
    /// None without a filter.
    pub fn new(spec: &SafetySpec, vehicle: Capability, dt: f64) -> Result<Option<Self>> {
        spec.validate()?;
        let Some(f) = &spec.filter else {
            return Ok(None);
        };
        if f.braking > vehicle.braking {
            return Err(Error::invalid(
                "safety.filter.braking",
                f.braking,
                format!(
                    "must not exceed the braking the vehicle can hold, {} m/s² (its a_max; a REMUS 100's a_ref): the barriers count on it",
                    vehicle.braking
                ),
            ));
        }
        // Two AUVs closing at their top speed stop within v²/α of each other: they look that far, and
        // go no faster than they can stop within what they see.
        let lookahead = vehicle
            .v_max
            .map_or(f.lookahead, |v| f.lookahead.max(v * v / f.braking));
        let v_sight = (f.braking * lookahead).sqrt();
        let v_limit = vehicle.v_max.map_or(v_sight, |v| v.min(v_sight));
        Ok(Some(Filter {
            separation: spec.separation + f.margin,
            clearance: spec.clearance + f.margin,
            braking: f.braking,
            inverse_braking: 1.0 / f.braking,
            gain: f.gain,
            // A vehicle that answers a lag T after its command follows ḣ = −γh(t − T), not ḣ = −γh:
            // that approaches h = 0 without crossing it only for γT ≤ 1/e.
            barrier_gain: if vehicle.lag > 0.0 {
                f.gain.min(1.0 / (std::f64::consts::E * vehicle.lag))
            } else {
                f.gain
            },
            lookahead,
            turn: f.turn,
            cruise: f.cruise.unwrap_or(f64::INFINITY),
            hold: f.hold,
            vehicle,
            v_sight,
            dt,
            activation: f.activation.max(4.0 * dt * v_limit),
        }))
    }

    /// The acceleration (m/s²) a neighbour is assumed to be able to have, for the uncertainty of what is
    /// heard of it: the vehicle's a_max, its surge limit for a torpedo, or, for a vehicle without
    /// either, the braking.
    pub fn assumed_acceleration(&self) -> f64 {
        match &self.vehicle.heading {
            Some(h) => h.surge.max(self.braking),
            None if self.vehicle.a_max.is_finite() => self.vehicle.a_max,
            None => self.braking,
        }
    }

    /// The AUV's stopping manoeuvre from velocity `v` (m/s, over the ground).
    fn stopping<const D: usize>(&self, v: Vector<D>) -> Stopping<D> {
        Stopping::new(v, self.braking, self.vehicle.lag)
    }

    /// Whether a vehicle that holds comes to rest wherever the law settles it, arriving no faster than
    /// it can stop at its goal (one that turns on the spot), rather than at the edge of its resting
    /// region (one that cannot rest, where its ring does not fit).
    pub fn rests_anywhere(&self) -> bool {
        self.vehicle.heading.is_some_and(|h| h.radius == 0.0)
    }

    /// The ring on which `count` vehicles that cannot rest loiter once arrived, in a safe area of radius
    /// `room` (m), in a current of speed `drift` (m/s) at the goal, when the filter holds them there;
    /// None for a vehicle that can rest, without `hold`, or when the ring (with the separation kept
    /// beyond it) does not fit in the safe area.
    pub fn ring(&self, count: usize, room: f64, drift: f64) -> Option<Ring> {
        let h = self.vehicle.heading.as_ref()?;
        if !self.hold || h.loiter <= 0.0 || h.radius <= 0.0 || count == 0 {
            return None;
        }
        let speed = self.ring_speed(h.loiter, drift);
        let close = if speed > 0.0 { speed } else { h.loiter };
        let radius = self.ring_radius(h, close, count, room);
        (radius + self.separation <= room).then_some(Ring {
            radius,
            speed,
            close,
            count,
            lane: self.separation,
            outer: room - self.separation,
        })
    }

    /// The ring's speed over the ground (m/s) in a current of speed `c` (m/s) for a vehicle whose fins
    /// steer it from `loiter` (m/s) through the water: in still water its loiter speed (within the
    /// cruise speed). In a current a vehicle on the ring swims at |s t̂ − c|, between |s − c| and s + c
    /// through the water: at s = loiter + c it never falls below its steerage way (at loiter speed over
    /// the ground, swept along with the water it lost it and was carried off its goal), if s + c leaves
    /// a tenth of its top speed to spare; in a current of at least its loiter speed the ring stands
    /// still (s = 0: each holds its slot swimming into the current at c); between, as fast as the top
    /// speed allows.
    fn ring_speed(&self, loiter: f64, c: f64) -> f64 {
        let still = loiter.min(self.cruise);
        if c <= 0.0 {
            return still;
        }
        let top = 0.9 * self.vehicle.v_max.unwrap_or(f64::INFINITY);
        if loiter + 2.0 * c <= top {
            loiter + c
        } else if c >= loiter {
            0.0
        } else {
            (top - c).max(still)
        }
    }

    /// The radius (m) of the ring on which `count` vehicles with limits `h` loiter at `speed` (m/s) in
    /// a safe area of radius `room` (m): at least twice the tightest turn and 2·D_s of ring per vehicle;
    /// beyond that, where the safe area has room, as much ring per vehicle as keeps two neighbouring
    /// slot-holders' pair barrier idle (the separation kept, the activation distance and the stopping
    /// distance at the ring's speed), so that the ring of a large fleet does not pack its vehicles
    /// 2·D_s apart with their barriers acting on every step; no wider than leaves the separation and
    /// a tightest turn's diameter inside the safe area.
    fn ring_radius(&self, h: &Heading, speed: f64, count: usize, room: f64) -> f64 {
        let (n, tau) = (count as f64, std::f64::consts::TAU);
        let tightest = (2.0 * h.radius).max(n * 2.0 * self.separation / tau);
        let stopping = speed * self.vehicle.lag + speed * speed / (2.0 * self.braking);
        let idle = n * (self.separation + self.activation + stopping) / tau;
        let widest = room - self.separation - 2.0 * h.radius;
        tightest.max(idle.min(widest))
    }

    /// The largest speed (m/s) a torpedo's command is shaped to: its cruise speed, within its top speed.
    pub fn cruise_speed(&self) -> f64 {
        self.cruise.min(self.vehicle.v_max.unwrap_or(f64::INFINITY))
    }

    /// How far from an AUV (m) the filter needs to know its neighbours.
    pub fn neighbour_range(&self) -> f64 {
        self.separation + self.lookahead
    }

    /// How far beyond an obstacle's surface (m) the filter acts.
    pub fn obstacle_range(&self) -> f64 {
        self.clearance + self.lookahead
    }

    /// Whether [`Self::neighbour`]'s first bound surely leaves a pair out, decided without a root or a
    /// division (most pairs in a swarm are left out, and the bounds' roots cost more than the rest of
    /// them): i moving at `mine` (or, for both of i's stopping paths at once, at their larger speed),
    /// j with `v2` = ‖p_j‖² (m²/s²), `d2` (m²) the square of their distance, `a` (m) the required
    /// separation plus the activation distance. None: surely left out; else an upper bound of j's speed
    /// (m/s) for [`Self::surely_drift_apart`]. Each test bounds the one it stands for from the safe side
    /// by a relative [`SURE`] beyond rounding, so a pair it leaves out the bound leaves out too, and the
    /// filter's results keep their bits.
    fn surely_stop_apart<const D: usize>(
        &self,
        d2: f64,
        a: f64,
        mine: &Envelope<D>,
        v2: f64,
    ) -> Option<f64> {
        let stops = (mine.base + mine.slope * v2) * (1.0 + SURE);
        // Kept only within the bound: a NaN distance or bound leaves the pair out.
        let within = d2 <= ((a + stops) * (1.0 + SURE)).powi(2);
        if !within {
            return None;
        }
        let mine = &mine.moving;
        // j's speed from above: √v ≤ (v/c + c)/2 for any c > 0, here i's speed.
        Some(if mine.speed > 0.0 {
            0.5 * (v2 * mine.inverse + mine.speed)
        } else {
            v2.sqrt()
        })
    }

    /// The first bound's stopping distances of i moving at `mine` and any j as a line in j's ‖p_j‖²
    /// (the same sum, taken apart once for all of i's neighbours): the sum of ‖p_i‖²/2α, ‖p_i‖·lag,
    /// ‖p_j‖²/2α and ‖p_j‖·lag, with ‖p_j‖ ≤ (‖p_j‖²/c + c)/2 for c i's speed (at rest, the speed it
    /// can stop from within what it sees).
    fn envelope<const D: usize>(&self, mine: Moving<D>) -> Envelope<D> {
        let (half, lag) = (0.5 * self.inverse_braking, self.vehicle.lag);
        let c = if mine.speed > 0.0 {
            mine.speed
        } else {
            self.v_sight
        };
        Envelope {
            moving: mine,
            base: mine.v2 * half + (mine.speed + 0.5 * c) * lag,
            slope: half + 0.5 * lag / c,
        }
    }

    /// As [`Self::surely_stop_apart`] for the second bound (the relative speed times the longer
    /// stopping time), i moving at `mine`, j at `p` (m/s) no faster than `speed` (m/s).
    fn surely_drift_apart<const D: usize>(
        &self,
        d2: f64,
        a: f64,
        mine: &Moving<D>,
        p: Vector<D>,
        speed: f64,
    ) -> bool {
        // x, the drift bound, squared: √d2 > a + x, i.e. L = d2 − a² − x² > 2ax, is L > 0 and L² > 4a²x².
        let time = (mine.speed.max(speed) * self.inverse_braking + self.vehicle.lag) * (1.0 + SURE);
        let x2 = (mine.p - p).norm_squared() * time * time;
        let l = d2 - a * a - x2 - SURE * (d2 + a * a + x2);
        l > 0.0 && l * l > 4.0 * a * a * x2 * (1.0 + SURE)
    }

    /// AUV i's half-space for the pair barrier with a neighbour j, `apart` = q_i − q_j (m) with its
    /// square `d2`, `required` (m) the separation widened by both AUVs' uncertainties, `mine` and
    /// `theirs` their velocities (over the ground): i's share of `ḣ_ij ≥ −γ h_ij` measured from braking
    /// (see the module). None when their stopping paths surely keep more than `acts_within` (m) beyond
    /// the required separation, or when i's acceleration cannot change how close they come.
    #[allow(clippy::too_many_arguments)]
    fn neighbour<const D: usize>(
        &self,
        apart: Vector<D>,
        d2: f64,
        required: f64,
        mine: &Moving<D>,
        theirs: &Moving<D>,
        acts_within: f64,
        braking: Vector<D>,
    ) -> Option<HalfSpace<D>> {
        // The paths come nearer than the distance now by at most the two stopping distances, and by at
        // most the relative speed times the longer stopping time: first the bound without roots.
        let (vi2, vj2) = (mine.v2, theirs.v2);
        let lag = self.vehicle.lag;
        let stops = (vi2 + vj2) / (2.0 * self.braking) + (mine.speed + theirs.speed) * lag;
        if d2 > (required + acts_within + stops).powi(2) {
            return None;
        }
        // √ is monotone, so √max(vi², vj²) is the larger of the two speeds.
        let drift = stops
            .min((mine.p - theirs.p).norm() * (mine.speed.max(theirs.speed) / self.braking + lag));
        if d2.sqrt() - required - drift > acts_within {
            return None;
        }
        let (mine, theirs) = (self.stopping(mine.p), self.stopping(theirs.p));
        let (tau, closest) = stopping::closest_approach(apart, &mine, &theirs);
        let d = closest.norm();
        let n = if d > 0.0 {
            closest * (1.0 / d)
        } else {
            first_axis()
        };
        // ḣ if both braked: the closing rate at the closest approach, ≥ 0.
        let braking_rate = n.dot(mine.velocity(tau) - theirs.velocity(tau));
        let slack = 0.5 * (self.barrier_gain * (d - required) + braking_rate);
        self.half_space(mine.sensitivity(tau, n), n, braking, slack)
    }

    /// The obstacle barrier's half-space for an AUV at `q`, `p` (m, m/s), keeping `own` (m) more than
    /// the clearance for the uncertainty of its position, its stopping path carried `adrift` (m) farther
    /// by the current while it turns to face it: `ḣ_k ≥ −γ h_k`; None when the
    /// obstacle is farther than the filter looks, or when the AUV's acceleration cannot change how close
    /// it comes. For a fixed obstacle h_k is the clearance its stopping path keeps; for a moving one, the
    /// one-dimensional braking barrier along the normal.
    fn obstacle<const D: usize>(
        &self,
        q: Vector<D>,
        p: Vector<D>,
        o: &Obstacle<D>,
        own: f64,
        braking: Vector<D>,
        adrift: Vector<D>,
    ) -> Option<HalfSpace<D>> {
        let clearance = self.clearance + own;
        if o.clearance(q) > clearance + self.lookahead + adrift.norm() {
            return None;
        }
        if o.moves() {
            return self.moving_obstacle(q, p, o, clearance);
        }
        let mine = self.stopping(p);
        let reach = mine.displacement(f64::INFINITY) + adrift;
        let (t, closest) = stopping::closest_on_path(o, q, reach);
        let near = o.closest(closest);
        if near.normal == Vector::ZERO {
            return None;
        }
        // ḣ if it braked: how fast the rest of its path's closest point moves away, ≥ 0.
        let braking_rate = (1.0 - t) * near.normal.dot(p);
        let slack = self.barrier_gain * (near.delta - clearance) + braking_rate;
        let a = mine.sensitivity(f64::INFINITY, near.normal) * t;
        self.half_space(a, near.normal, braking, slack)
    }

    /// The one-dimensional barrier for an obstacle that moves: h_k = √(2α(δ − D_c)) + n̂·(p − v_k),
    /// D_c the `clearance` (m) kept.
    fn moving_obstacle<const D: usize>(
        &self,
        q: Vector<D>,
        p: Vector<D>,
        o: &Obstacle<D>,
        clearance: f64,
    ) -> Option<HalfSpace<D>> {
        let near = o.closest(q);
        if near.normal == Vector::ZERO {
            return None;
        }
        let n = near.normal;
        let relative = p - o.velocity;
        let s = n.dot(relative);
        let (root, h) = braking_barrier(2.0 * self.braking, near.delta - clearance, s);
        let beta =
            self.gain * h + self.braking * s / root + o.shape.curvature(q, near.delta, relative, s);
        Some(HalfSpace {
            normal: -n,
            offset: beta,
        })
    }

    /// The half-space, as a unit normal and offset, of a barrier's condition measured from braking:
    /// `a·(u − b) ≥ −slack`, where `a` = ∂h/∂p plus, for the step's own displacement ½u·dt², ½dt·∂h/∂q
    /// with ∂h/∂q = `n`, and b is the `braking` acceleration, which meets the condition whenever the
    /// slack is ≥ 0. None when the acceleration does not change h.
    fn half_space<const D: usize>(
        &self,
        dh_dp: Vector<D>,
        n: Vector<D>,
        braking: Vector<D>,
        slack: f64,
    ) -> Option<HalfSpace<D>> {
        let a = dh_dp + n * (0.5 * self.dt);
        let size = a.norm();
        if size == 0.0 {
            return None;
        }
        Some(HalfSpace {
            normal: a * (-1.0 / size),
            offset: (slack - a.dot(braking)) / size,
        })
    }

    /// The filtered control of AUV `me`, whose control law asks `wanted` (m/s²), among its
    /// `neighbours` (velocities over the ground) and `obstacles`; `constraints` is a buffer the caller
    /// reuses.
    pub fn filter<'a, const D: usize>(
        &self,
        me: &Own<D>,
        wanted: Vector<D>,
        neighbours: impl Iterator<Item = Seen<D>>,
        obstacles: impl Iterator<Item = &'a Obstacle<D>>,
        constraints: &mut Vec<HalfSpace<D>>,
    ) -> (Vector<D>, Intervention) {
        constraints.clear();
        let mut wanted = self.shape(me, wanted);
        let mut start = self.steerage(me, wanted);
        let (q, own) = (me.q, me.uncertainty);
        let ground = if me.drift == Vector::ZERO {
            me.p
        } else {
            me.p + me.drift
        };
        // Backing, its box is the one astern (the normal one is along its course, here astern).
        let achievable = match self.vehicle.astern(me.command, me.heading, self.dt) {
            Some(astern) if me.ahead() < 0.0 => astern,
            _ => self.vehicle.achievable(me.command, me.heading, self.dt),
        };
        achievable.faces(constraints);
        // The backup: braking over the ground at α (to a stop within the step when that is gentler),
        // the nearest the vehicle can have of it.
        let speed = ground.norm();
        let rate = if speed > 0.0 {
            self.braking.min(speed / self.dt)
        } else {
            0.0
        };
        let mut braking = if speed > 0.0 {
            ground * (-rate / speed)
        } else {
            Vector::ZERO
        };
        if achievable.radius.is_infinite() {
            braking = achievable.nearest(braking);
        }
        if me.drift == Vector::ZERO && self.vehicle.heading.is_none() {
            // Still water: one limit, the lower of the two, never asking more than braking gives.
            let limit = self
                .vehicle
                .v_max
                .map_or(self.v_sight, |v| v.min(self.v_sight));
            speed_limit(ground, limit, -rate, self.gain, constraints);
        } else {
            let top = self
                .vehicle
                .v_max
                .filter(|_| self.vehicle.heading.is_none());
            for (v, limit) in [(ground, Some(self.v_sight)), (me.command, top)] {
                if let Some(limit) = limit {
                    let along = v.unit_or_zero().dot(braking);
                    speed_limit(v, limit, along, self.gain, constraints);
                }
            }
        }
        // A vehicle still turning to what its command set (a REMUS after its reference) may go either
        // way between: both stopping paths keep clear.
        let turning = me.command.unit_or_zero() * me.p.norm() + me.drift;
        let both = (turning - ground).norm() > 1e-9 * (1.0 + ground.norm());
        // A vehicle that swims along its heading stops over the ground only once it faces the current:
        // while it turns from its heading to face it (at its top turn rate) the water carries it on.
        let adrift = match &self.vehicle.heading {
            Some(h) if me.drift != Vector::ZERO => me.drift * (me.off_the_current() / h.turn_rate),
            _ => Vector::ZERO,
        };
        for o in obstacles {
            if let Some((_, ahead)) = start {
                let (_, closest) = stopping::closest_on_path(o, q, ahead);
                if o.closest(closest).delta <= self.clearance + own {
                    start = None;
                }
            }
            constraints.extend(self.obstacle(q, ground, o, own, braking, adrift));
            if both {
                constraints.extend(self.obstacle(q, turning, o, own, braking, adrift));
            }
        }
        let hard = constraints.len();
        if let Some((command, _)) = start {
            wanted = command;
        }
        // A pair barrier can bind only if ‖∂h/∂p‖·‖u − b‖ ≥ ½γh: u is no farther from the braking b than
        // twice the wanted acceleration's distance from it (b is feasible, u the closest feasible to it),
        // and ‖∂h/∂p‖ ≤ ‖v‖/α + lag + ½dt. Beyond that, or beyond the activation distance, the pair waits:
        // it cannot get inside within a step, and once it acts braking is there to meet it.
        let idle_beyond = 4.0
            * (wanted.norm() + self.braking)
            * (speed / self.braking + self.vehicle.lag + 0.5 * self.dt)
            / self.barrier_gain;
        let acts_within = idle_beyond.min(self.activation);
        let paths = (Moving::new(ground), both.then(|| Moving::new(turning)));
        // What bounds both paths' first test at once.
        let envelope = self.envelope(paths.1.map_or(paths.0, |t| paths.0.faster(t)));
        for j in neighbours {
            let apart = q - j.q;
            let required = self.separation + own + j.uncertainty;
            let d2 = apart.norm_squared();
            // Farther than the filter looks.
            if d2 > (required + self.lookahead).powi(2) {
                continue;
            }
            let (v2, a) = (j.p.norm_squared(), required + acts_within);
            let Some(speed) = self.surely_stop_apart(d2, a, &envelope, v2) else {
                continue;
            };
            let near = |mine: &Moving<D>| !self.surely_drift_apart(d2, a, mine, j.p, speed);
            let (first, second) = (near(&paths.0), paths.1.as_ref().is_some_and(near));
            if !(first || second) {
                continue;
            }
            let theirs = Moving {
                p: j.p,
                v2,
                speed: v2.sqrt(),
                inverse: 0.0, // read of i's own velocity only: no division here
            };
            let pair =
                |mine| self.neighbour(apart, d2, required, mine, &theirs, acts_within, braking);
            if first {
                constraints.extend(pair(&paths.0));
            }
            if let Some(turning) = paths.1.as_ref().filter(|_| second) {
                constraints.extend(pair(turning));
            }
        }
        // Without a vehicle limit, no more than the law asked or twice the braking: the barriers are
        // linearised over one step, which a far larger acceleration would outrun.
        let radius = if achievable.radius.is_finite() {
            achievable.radius
        } else if self.vehicle.heading.is_some() {
            f64::INFINITY
        } else {
            wanted.norm().max(2.0 * self.braking)
        };
        let (mut u, mut outcome) = lp::solve(constraints, hard, radius, wanted);
        // Blocked (less than half of what it asked for is left): it steers to its right instead.
        if self.turn != 0.0 && wanted.dot(u) < 0.5 * wanted.norm_squared() {
            (u, outcome) = lp::solve(constraints, hard, radius, turned_right(wanted, self.turn));
        }
        // Below steerage way, where going ahead cannot keep its barriers (a neighbour or an obstacle
        // ahead, closing as it drifts), a vehicle that may back does: at rest it cannot turn away, and
        // left to drift it would run in. Its box's faces come first among the constraints.
        let mut achievable = achievable;
        if outcome != Outcome::Feasible {
            if let Some(astern) = self.vehicle.astern(me.command, me.heading, self.dt) {
                let mut faces = Vec::with_capacity(2 * D);
                astern.faces(&mut faces);
                constraints[..faces.len()].copy_from_slice(&faces);
                (u, outcome) = lp::solve(constraints, hard, radius, wanted);
                achievable = astern;
            }
        }
        // Relaxed or not, the vehicle can do no more than its box.
        if achievable.radius.is_infinite() {
            u = achievable.nearest(u);
        }
        // What the vehicle's own limits would have made of it (as the program starts from).
        let limited = achievable.nearest(wanted);
        let kept = if achievable.radius.is_finite() {
            u == limited
        } else {
            (u - limited).norm() <= 1e-12 * (1.0 + limited.norm())
        };
        let what = match outcome {
            Outcome::Feasible if kept => Intervention::None,
            Outcome::Feasible => Intervention::Adjusted,
            Outcome::SoftRelaxed => Intervention::NeighboursRelaxed,
            Outcome::HardRelaxed => Intervention::AllRelaxed,
        };
        (u, what)
    }
}

impl Filter {
    /// The law's command `wanted` (m/s²) shaped for a vehicle that swims along its heading: along its
    /// course at most what brings its speed, at the barrier gain's rate, to the cruise speed and, when it
    /// holds, to what it can stop from before its resting place, √(2α·rest) (to rest, braking straight,
    /// once there), each over the ground; a point mass's is kept.
    fn shape<const D: usize>(&self, me: &Own<D>, wanted: Vector<D>) -> Vector<D> {
        if self.vehicle.heading.is_none() {
            return wanted;
        }
        // In a current its speed, its course and its rest are over the ground.
        let (speed, course) = me.course();
        let holding = self.hold && me.rest <= 0.0;
        let top = if self.hold {
            self.cruise
                .min((2.0 * self.braking * me.rest.max(0.0)).sqrt())
        } else {
            self.cruise
        };
        if top.is_infinite() && me.loiter.is_none() {
            return wanted;
        }
        if let Some(aim) = me.loiter {
            // Loitering: it keeps its speed at the ring's along its course (never losing steerage way)
            // and turns toward the ring's flow. Its fins steer it through the water: its speed, course
            // and steerage way are reckoned there (in a current, the ring's velocity less the current).
            let floor = self.vehicle.heading.map_or(0.0, |h| h.loiter);
            let (speed, course) = me.through_water();
            let aim = aim - me.drift;
            let turn = aim - me.command;
            let across = turn - course * turn.dot(course);
            return (course * (aim.norm().max(floor) - speed) + across) * self.gain;
        }
        let along = wanted.dot(course);
        if holding {
            return course * along.min(-self.gain * speed);
        }
        let most = self.gain * (top - speed);
        if along > most {
            wanted + course * (most - along)
        } else {
            wanted
        }
    }
}

impl Filter {
    /// A vehicle whose fins turn it only as it moves, on its way below its steerage way, whose shaped
    /// command `wanted` (m/s²) asks it for no speed ahead (the way behind it, or a standstill among the
    /// law's terms): at rest it could never turn, nor start again. It is sent ahead to its steerage
    /// way instead, at the barrier gain's rate, turning as the law asks across its course: that
    /// command, and the path ahead (m) that must be clear of obstacles for it (the stopping distance
    /// from steerage way and a tightest turn's radius; see [`Filter::filter`]). None: the law's
    /// command stands.
    fn steerage<const D: usize>(
        &self,
        me: &Own<D>,
        wanted: Vector<D>,
    ) -> Option<(Vector<D>, Vector<D>)> {
        let h = self.vehicle.heading.as_ref()?;
        if h.radius <= 0.0 || me.loiter.is_some() || (self.hold && me.rest <= 0.0) {
            return None;
        }
        let (mut speed, mut course) = me.through_water();
        if me.ahead() < 0.0 {
            // Backing: ahead is along its heading, its speed that way below zero.
            let mut heading = Vector::ZERO;
            (heading.0[0], heading.0[1]) = (me.heading.cos(), me.heading.sin());
            (speed, course) = (-speed, heading);
        }
        let along = wanted.dot(course);
        if speed >= h.loiter || along > 0.0 {
            return None;
        }
        let start = wanted - course * along + course * (self.gain * (h.loiter - speed));
        let ahead =
            h.loiter * self.vehicle.lag + h.loiter * h.loiter / (2.0 * self.braking) + h.radius;
        Some((start, course * ahead))
    }
}

/// The speed limit `v·u ≤ γ(v_lim² − ‖v‖²)/2` on velocity `v` (m/s), `limit` v_lim (m/s); above it,
/// asking for no more deceleration along v̂ than the backup gives (`backup`, its component along v̂,
/// m/s²), so that braking stays feasible beside every barrier (they are all measured from it).
fn speed_limit<const D: usize>(
    v: Vector<D>,
    limit: f64,
    backup: f64,
    gain: f64,
    out: &mut Vec<HalfSpace<D>>,
) {
    let speed = v.norm();
    if speed > 0.0 {
        out.push(HalfSpace {
            normal: v * (1.0 / speed),
            offset: (0.5 * gain * (limit * limit - speed * speed) / speed).max(backup),
        });
    }
}

/// The shortest gap (m) the barrier's square root is taken of, so that it stays finite at the boundary.
const SMALLEST_GAP: f64 = 1e-9;

/// `(root, h)` of a braking barrier for a gap g (m) beyond the required distance, closing rate s (m/s)
/// and braking factor k (m/s²): root = √(k|g|) and h = ±root + s, the sign of g, so that inside the
/// required distance (g < 0) the same condition ḣ ≥ −γh asks the AUVs to move apart, the harder the
/// deeper in.
fn braking_barrier(k: f64, gap: f64, s: f64) -> (f64, f64) {
    let root = (k * gap.abs().max(SMALLEST_GAP)).sqrt();
    (root, if gap >= 0.0 { root + s } else { s - root })
}

/// `v` turned clockwise (seen from above, about the vertical in 3-D) by `angle` (rad).
fn turned_right<const D: usize>(v: Vector<D>, angle: f64) -> Vector<D> {
    let (sin, cos) = angle.sin_cos();
    let mut out = v;
    out.0[0] = cos * v.0[0] + sin * v.0[1];
    out.0[1] = -sin * v.0[0] + cos * v.0[1];
    out
}

fn first_axis<const D: usize>() -> Vector<D> {
    let mut x = Vector::ZERO;
    x.0[0] = 1.0;
    x
}

#[cfg(test)]
mod tests {
    use super::*;

    fn filter(braking: f64, lag: f64) -> Filter {
        let spec = SafetySpec {
            separation: 1.6,
            clearance: 0.8,
            filter: Some(FilterSpec {
                braking,
                gain: 1.0,
                margin: 0.2,
                lookahead: 10.0,
                activation: 3.0,
                turn: 0.0,
                cruise: None,
                hold: false,
            }),
        };
        let vehicle = Capability {
            braking,
            a_max: f64::INFINITY,
            v_max: None,
            lag,
            heading: None,
        };
        Filter::new(&spec, vehicle, 0.02).unwrap().unwrap()
    }

    #[test]
    fn a_pair_the_tests_without_roots_leave_out_the_exact_bounds_leave_out() {
        let (mut far, mut left_out_far) = (0, 0);
        for case in 0..30_000u64 {
            let mut c = 0;
            let mut r = || {
                c += 1;
                crate::random::uniform(11, case, 0, 0, c)
            };
            let (braking, lag) = (0.1 + 3.0 * r(), if case % 2 == 0 { 0.0 } else { r() });
            let f = filter(braking, lag);
            let mut v = || Vector([4.0 * r() - 2.0, 4.0 * r() - 2.0]);
            let (mine, other, p) = (Moving::new(v()), Moving::new(v()), v());
            // Also i at rest, and both alike.
            let mine = match case % 7 {
                0 => Moving::new(Vector::ZERO),
                1 => Moving::new(p),
                _ => mine,
            };
            let v2 = p.norm_squared();
            let theirs = Moving {
                p,
                v2,
                speed: v2.sqrt(),
                inverse: 0.0,
            };
            let (required, acts_within) = (1.8 + r(), 0.1 + 3.0 * r());
            let a = required + acts_within;
            // A distance at random, or on one of the exact bounds' edges, where rounding decides.
            let stops = (mine.v2 + v2) / (2.0 * braking) + (mine.speed + theirs.speed) * lag;
            let drift =
                stops.min((mine.p - p).norm() * (mine.speed.max(theirs.speed) / braking + lag));
            let wobble = 1.0 + 1e-14 * (r() - 0.5);
            let d = match case % 3 {
                0 => 30.0 * r(),
                1 => (a + stops) * wobble,
                _ => (a + drift) * wobble,
            };
            let apart = Vector([d * 0.6, -d * 0.8]);
            let d2 = apart.norm_squared();
            let kept = |m: &Moving<2>| {
                f.neighbour(apart, d2, required, m, &theirs, acts_within, Vector::ZERO)
                    .is_some()
            };
            let left_out = |envelope: &Moving<2>, m: &Moving<2>| match f.surely_stop_apart(
                d2,
                a,
                &f.envelope(*envelope),
                v2,
            ) {
                None => true,
                Some(speed) => f.surely_drift_apart(d2, a, m, p, speed),
            };
            assert!(!(left_out(&mine, &mine) && kept(&mine)), "case {case}");
            // Both of a torpedo's paths bounded at once.
            let both = mine.faster(other);
            assert!(!(left_out(&both, &mine) && kept(&mine)), "case {case}");
            assert!(!(left_out(&both, &other) && kept(&other)), "case {case}");
            if case % 3 == 0 && d > 2.0 * (a + stops) {
                far += 1;
                left_out_far += usize::from(left_out(&mine, &mine));
            }
        }
        // And they do their work: a pair far beyond the bounds is left out without a root.
        assert!(left_out_far > far * 9 / 10, "{left_out_far} of {far}");
    }
}
