//! Formations (docs/formations.md): a shape of slots kept round a reference point that travels along
//! waypoints, in a frame that turns with the direction of travel.
//!
//! **The reference.** A virtual leader starts at the swarm's centroid and flies the waypoints at a
//! cruising speed v₀, slowed by the slowest AUV's slot error (v = v₀·τ/max(τ, e_max), τ the tolerance)
//! and where its heading still has to turn (by cos of the heading error), its heading turning at most
//! ω_max = v₀/max(ρ, spacing) (ρ the farthest slot), so the outer slots move at most twice v₀. With
//! `leader = k` AUV k flies the virtual leader's slot and the others' slots are placed about where AUV
//! k is (leader–follower), the virtual leader slowed by the followers' errors.
//!
//! **The law** (a virtual structure, Lewis & Tan 1997, with consensus on the slot errors, Ren & Beard
//! 2008): AUV i, its slot s_i moving at ṡ_i, asks the velocity over ground
//! `v_i = ṡ_i + sat(k_q (s_i − q_i), v₀) − k_c Σ_j [(q_i − s_i) − (q_j − s_j)] + separation` and accelerates
//! `u_i = k_v (v_i − c(q_i) − p_i)` (c the current), beside the law's obstacle terms, in place of the
//! α-lattice and the target terms. The separation term asks v₀·(r_s/d − 1) away from a neighbour at d
//! closer than r_s, 0.6 of the smallest slot distance; the safety filter, when on, keeps its guarantees after all of it.
//!
//! **Torpedoes** (the REMUS 100: no stopping, sliding or turning on the spot) keep their slots by
//! line-of-sight guidance instead, within their speeds, behind a reference that turns no tighter than
//! they can follow and flies on past its last waypoint ([`Torpedo`], docs/formations.md).
//!
//! **Slots** are assigned at the start and whenever the shape changes or an AUV is lost, by CAPT's
//! criterion (least sum of squared distances, [`crate::planning::assign`]).

mod route;
mod shape;
mod spec;
pub mod survey;

pub use shape::{offsets, rotate, width, Turn};
pub use spec::{FormationSpec, Gains, Loss, Reshape, Shape, DEFAULT_SPEED};
pub use survey::{Coverage, CoverageReport, SurveySpec};

use crate::control::Law;
use crate::current::Current;
use crate::error::Result;
use crate::neighbors::Neighbours;
use crate::obstacles::Obstacle;
use crate::planning::{assign, GuidanceSpec};
use crate::safety::Capability;
use crate::vector::Vector;
use serde::Serialize;

/// The formation as compiled with its world: its specification, the speeds derived and the law's
/// obstacle terms that act beside it.
#[derive(Clone, Debug)]
pub struct FormationLaw<const D: usize> {
    pub spec: FormationSpec,
    /// The reference point's cruising speed v₀ (m/s).
    pub speed: f64,
    /// The law's terms that act on obstacles (the α-lattice and the target terms taken off).
    pub obstacle_law: Law<D>,
    /// The clearance (m) a safe run keeps from obstacles: the narrow rule keeps it beside its margin.
    pub clearance: f64,
    /// For vehicles that cannot stop or slide and turn only as they move (the REMUS 100): what its
    /// slots may ask of them. None for point masses and vehicles that turn on the spot.
    pub torpedo: Option<Torpedo>,
    /// With `[guidance]`: how the reference point's transit legs are planned round obstacles (see
    /// [`route`]).
    pub guidance: Option<GuidanceSpec>,
}

/// What a formation may ask of a vehicle that swims only forward, within a speed range, and turns on
/// no circle tighter than its turning radius (docs/formations.md, "REMUS 100 vehicles").
#[derive(Clone, Copy, Debug)]
pub struct Torpedo {
    /// The slowest speed (m/s) a slot asks (its fins steer it above it): a quarter of the top speed,
    /// or its steerage way if faster.
    pub slowest: f64,
    /// The fastest speed (m/s) a slot asks: 0.9 of the top speed, to leave a slot's way to catch up.
    pub fastest: f64,
    /// Its smallest turning radius (m); no slot turns on a circle tighter than twice it.
    pub radius: f64,
    /// The reference point's slowest speed (m/s): 0.8 of the cruising speed.
    pub reference_slowest: f64,
    /// How far ahead (m) along its slot's way an AUV aims: what it covers at its fastest in twice
    /// [`COURSE_TIME`] (so the cross-track loop is twice as slow as the course loop within it), and
    /// at least twice its turning radius.
    pub look_ahead: f64,
    /// The fastest it is asked to turn (rad/s): half its turn rate.
    pub turn_rate: f64,
    /// How fast (m/s) a slot moves in the frame while the slots change (forming at the start, a change
    /// of shape, a loss): half the way from the cruising speed to the nearer end of the speed range,
    /// so a slot moving at the reference's speed and this much more or less stays within it.
    pub reshape_speed: f64,
}

impl<const D: usize> FormationLaw<D> {
    /// With `law` the world's and `top_speed` the vehicle's (m/s), if it has one.
    pub fn new(
        spec: &FormationSpec,
        law: &Law<D>,
        vehicle: &Capability,
        clearance: f64,
    ) -> Result<Self> {
        spec.validate(D)?;
        if let (Some(s), Some(v)) = (spec.speed, vehicle.v_max) {
            if s > v {
                return Err(crate::error::Table("formation").invalid(
                    "speed",
                    s,
                    format!(
                        "must not exceed the vehicle's top speed, {v} m/s: the AUVs could not keep up \
                         with their slots"
                    ),
                ));
            }
        }
        let torpedo = match (&vehicle.heading, vehicle.v_max) {
            (Some(h), Some(top)) if h.radius > 0.0 => {
                let (slowest, fastest) = (h.steerage.max(top / 4.0), 0.9 * top);
                Some((slowest, fastest, h.radius, h.turn_rate))
            }
            _ => None,
        };
        let speed = spec.speed.unwrap_or_else(|| match torpedo {
            Some((slowest, fastest, _, _)) => 0.5 * (slowest + fastest),
            None => vehicle.v_max.map_or(DEFAULT_SPEED, |v| 0.5 * v),
        });
        let torpedo = match torpedo {
            Some((slowest, fastest, radius, rate)) => {
                if speed <= slowest || speed > fastest {
                    return Err(crate::error::Table("formation").invalid(
                        "speed",
                        speed,
                        format!(
                            "must be above {slowest:.3} m/s and at most {fastest:.3} m/s for this vehicle, \
                             which cannot stop or slide: its slots must leave it speed to steer by and \
                             to catch up (none: {:.3} m/s)",
                            0.5 * (slowest + fastest)
                        ),
                    ));
                }
                Some(Torpedo {
                    slowest,
                    fastest,
                    radius,
                    reference_slowest: 0.8 * speed,
                    look_ahead: (2.0 * COURSE_TIME * fastest).max(2.0 * radius),
                    turn_rate: 0.5 * rate,
                    reshape_speed: 0.5 * (speed - slowest).min(fastest - speed),
                })
            }
            None => None,
        };
        Ok(FormationLaw {
            speed,
            obstacle_law: law.obstacle_terms()?,
            clearance,
            spec: spec.clone(),
            torpedo,
            guidance: None,
        })
    }

    /// The tightest radius (m) the reference point may turn on with slots `o` about it: 0 for point
    /// masses; for a torpedo, one on which every slot turns on a circle at least twice its turning
    /// radius, the inner slots no slower than it steers at the reference's slowest speed, and the
    /// outer ones no faster than its fastest at the cruising speed, each with a fifth of the way to
    /// the cruising speed in hand (a slot ρ from the reference point
    /// turning with it at v on radius R moves between v(R − ρ)/R and v(R + ρ)/R).
    pub fn turn_radius(&self, o: &[Vector<D>]) -> f64 {
        let Some(t) = &self.torpedo else {
            return 0.0;
        };
        let (lo, hi) = self.in_hand(t);
        let rho = shape::radius(o);
        (rho + 2.0 * t.radius)
            .max(rho * t.reference_slowest / (t.reference_slowest - lo).max(1e-9))
            .max(rho * self.speed / (hi - self.speed).max(1e-9))
    }

    /// The speeds (m/s) a torpedo's slots keep to: its speed range with a fifth of the way to the
    /// cruising speed kept in hand at each end, for the AUVs to make up the errors of a turn's start
    /// and end (a REMUS changes its speed at 0.1 m/s²).
    fn in_hand(&self, t: &Torpedo) -> (f64, f64) {
        (
            t.slowest + 0.2 * (self.speed - t.slowest),
            t.fastest - 0.2 * (t.fastest - self.speed),
        )
    }

    /// The fastest (rad/s) a torpedo formation's frame may turn with its reference point at `v` (m/s),
    /// its slots at most `rho` (m) from it and moving in the frame at up to `moving` (m/s): a slot
    /// moves at v ± ω ρ ± `moving`, kept within [`FormationLaw::in_hand`]'s speeds (while the slots
    /// move, within the speed range itself: their move takes what is kept in hand), and turns on a
    /// circle of radius at least v/ω − ρ, kept at least twice the turning radius. Turned no faster,
    /// the frame lags a way that bends more sharply, rather than ask a slot for a speed or a turn its
    /// AUV cannot make.
    fn torpedo_turn_rate(&self, t: &Torpedo, v: f64, rho: f64, moving: f64) -> f64 {
        let (lo, hi) = if moving > 0.0 {
            (t.slowest, t.fastest)
        } else {
            self.in_hand(t)
        };
        let by_speed = if rho > 0.0 {
            (v - moving - lo).min(hi - moving - v) / rho
        } else {
            f64::INFINITY
        };
        by_speed.min(v / (rho + 2.0 * t.radius)).max(0.0)
    }

    /// Whether the reference point flies on past its last waypoint: a torpedo formation behind a virtual
    /// leader (its AUVs cannot rest).
    pub fn flies_on(&self) -> bool {
        self.torpedo.is_some() && self.spec.leader.is_none()
    }

    /// How far (m) an AUV looks for neighbours: 1.5 spacings (consensus and separation).
    pub fn interaction_range(&self) -> f64 {
        1.5 * self
            .spec
            .spacing
            .max(self.spec.layer_spacing.unwrap_or(0.0))
    }
}

/// How long (s) the shape in force must fit the way before a narrowed formation takes it again.
pub const WIDEN_AFTER: f64 = 10.0;

/// What a formation measured over a run.
#[derive(Clone, Debug, Default, Serialize)]
pub struct Report {
    /// The RMS and the largest slot error (m) over the AUVs in the formation and the steps since it
    /// first formed (every step if it never did).
    pub slot_error_rms: f64,
    pub slot_error_max: f64,
    /// When every AUV was first within the tolerance of its slot (s); NaN if never.
    pub formed_time: f64,
    /// How long (s) every AUV in the formation was within the tolerance of its slot.
    pub time_in_formation: f64,
    /// The tolerance (m), and the time step (s) of the series.
    pub tolerance: f64,
    pub dt: f64,
    /// The slot error (m) at every step: RMS and largest over the AUVs in the formation.
    pub series_rms: Vec<f64>,
    pub series_max: Vec<f64>,
    /// Where the reference point was at every step (m), (steps + 1, D) row-major.
    pub reference: Vec<f64>,
    /// The length (m) of the reference point's way, and whether it reached its last waypoint.
    pub reference_path_length: f64,
    pub finished: bool,
    /// Each AUV's slot at the end (−1: lost).
    pub slot_of: Vec<i64>,
    /// With a survey: what it covered.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub coverage: Option<CoverageReport>,
    /// The changes of shape: when (s) and to which.
    pub reshapes: Vec<(f64, String)>,
    /// The times (s) slots were assigned anew.
    pub assignments: Vec<f64>,
}

/// A layout `fits` checks: its key (shape, spacing, AUVs), its slots, and its reach behind and ahead (m).
type FitLayout<const D: usize> = ((Shape, f64, usize), Vec<Vector<D>>, (f64, f64));

/// A formation's memory: the reference point, the shape in force and each AUV's slot.
#[derive(Clone, Debug)]
pub struct Formation<const D: usize> {
    shape: Shape,
    spacing: f64,
    offsets: Vec<Vector<D>>,
    /// Each AUV's slot (an index into `offsets`), None once lost.
    slot_of: Vec<Option<usize>>,
    /// Where each lost AUV holds (m).
    hold: Vec<Vector<D>>,
    reference: Vector<D>,
    yaw: f64,
    /// The frame's heading now and on the way's last leg, where the AUVs end.
    turn: Turn,
    final_turn: Turn,
    waypoints: Vec<Vector<D>>,
    next: usize,
    /// Each AUV's slot (m) and the slot's velocity over ground (m/s) at the current state.
    slots: Vec<Vector<D>>,
    slot_velocity: Vec<Vector<D>>,
    scheduled: usize,
    /// The shape the schedule (or the start) gives, and whether the narrow shape stands in for it.
    planned: (Shape, f64),
    narrowed: bool,
    fitting_since: Option<f64>,
    /// The planned layout `fits` checks, for (shape, spacing, AUVs in the formation), with how far (m)
    /// it reaches behind and ahead of the reference point.
    fitting: Option<FitLayout<D>>,
    coverage: Option<Coverage>,
    /// The survey's waypoints (m), for the report.
    pattern: Vec<f64>,
    sum_squares: f64,
    counted: u64,
    report: Report,
    /// Whether the reference flies on past the last waypoint (torpedoes behind a virtual leader).
    flies_on: bool,
    /// A torpedo formation's slots while they change: each slot's offset when the change began (empty
    /// when no change is under way), when it began and how long it takes (s), and how far through it
    /// they are (0 to 1). Each slot moves in the frame from there to its own offset at a steady rate.
    from: Vec<Vector<D>>,
    change: (f64, f64),
    blend: f64,
    /// Past its last waypoint, the side a torpedo formation's holding circle turns to (+1 left, −1
    /// right), chosen when it gets there.
    holding: Option<f64>,
    /// How fast (rad/s) the frame turns over the step ahead.
    omega: f64,
}

impl<const D: usize> Formation<D> {
    /// At the start, for AUVs at `q` (m) heading for `target` (m) when no waypoints are given, among
    /// `obstacles` where they are (its transit legs planned round them with guidance).
    pub fn new(
        law: &FormationLaw<D>,
        q: &[Vector<D>],
        target: Vector<D>,
        dt: f64,
        obstacles: &[Obstacle<D>],
    ) -> Result<Self> {
        let spec = &law.spec;
        spec.check_swarm(q.len())?;
        let centroid = q.iter().fold(Vector::ZERO, |a, &b| a + b) * (1.0 / q.len() as f64);
        let start = match spec.leader {
            Some(l) => q[l],
            None => centroid,
        };
        let mut waypoints: Vec<Vector<D>> = match (&spec.waypoints, &spec.survey) {
            (Some(w), _) => w.iter().map(|p| Vector::from_slice(p)).collect(),
            (None, Some(_)) => Vec::new(),
            (None, None) => vec![target],
        };
        // The legs guidance plans: to each waypoint given (or the target), and to the survey's first line.
        let mut legs: Vec<route::Leg<D>> = waypoints
            .iter()
            .enumerate()
            .map(|(k, &to)| route::Leg {
                to,
                key: match spec.waypoints {
                    Some(_) => format!("formation.waypoints[{k}]"),
                    None => "target.position".into(),
                },
            })
            .collect();
        // The tightest turn (m) the shape's slots can follow: the survey's and the corners'.
        let turn_radius = law.turn_radius(&offsets::<D>(
            spec.shape,
            spec.spacing,
            q.len(),
            spec.layers,
            spec.layer_spacing.unwrap_or(spec.spacing),
            spec.slots.as_deref(),
        ));
        let mut pattern = Vec::new();
        if let Some(survey) = &spec.survey {
            let from = waypoints.last().copied().unwrap_or(start);
            let depth = survey
                .depth
                .unwrap_or(if D == 3 { centroid.0[D - 1] } else { 0.0 });
            // One pass is as wide as a layer's AUVs side by side.
            let pass = q.len().div_ceil(spec.layers) as f64 * spec.spacing;
            let lines = survey.lawnmower(pass, turn_radius, from, depth);
            pattern = lines.iter().flat_map(|v| v.0).collect();
            legs.push(route::Leg {
                to: lines[0],
                key: "formation.survey.area".into(),
            });
            waypoints.extend(lines);
        }
        if let Some(g) = &law.guidance {
            let planned = route::route(law, g, start, &legs, q.len(), obstacles)?;
            // The survey's lines after its first point are flown as they are.
            waypoints = planned
                .into_iter()
                .chain(waypoints.into_iter().skip(legs.len()))
                .collect();
        }
        if law.torpedo.is_some() {
            // Corners rounded so that the slots can follow them (the survey's turns already are).
            let mut way = vec![start];
            way.extend(waypoints);
            waypoints = fillet(&way, turn_radius);
            waypoints.remove(0);
        }
        let yaw = heading_to(start, waypoints[0]).unwrap_or(0.0);
        let final_yaw = match waypoints.len() {
            1 => yaw,
            // A planned way may end on a short last piece past an obstacle's corner: the formation
            // ends heading along the last piece at least a spacing long.
            k if law.guidance.is_some() => (1..k)
                .rev()
                .find(|&j| (waypoints[j] - waypoints[j - 1]).norm() >= spec.spacing)
                .and_then(|j| heading_to(waypoints[j - 1], waypoints[j]))
                .unwrap_or(yaw),
            k => heading_to(waypoints[k - 2], waypoints[k - 1]).unwrap_or(yaw),
        };
        let mut f = Formation {
            shape: spec.shape,
            spacing: spec.spacing,
            offsets: Vec::new(),
            // Every AUV keeps a slot until it is lost; the assignment below says which.
            slot_of: vec![Some(0); q.len()],
            hold: vec![Vector::ZERO; q.len()],
            reference: start,
            yaw,
            turn: Turn::by(yaw),
            final_turn: Turn::by(final_yaw),
            waypoints,
            next: 0,
            slots: vec![Vector::ZERO; q.len()],
            slot_velocity: vec![Vector::ZERO; q.len()],
            scheduled: 0,
            planned: (spec.shape, spec.spacing),
            narrowed: false,
            fitting_since: None,
            fitting: None,
            coverage: spec.survey.as_ref().map(Coverage::new),
            pattern,
            sum_squares: 0.0,
            counted: 0,
            flies_on: law.flies_on(),
            from: Vec::new(),
            change: (0.0, 0.0),
            blend: 1.0,
            holding: None,
            omega: 0.0,
            report: Report {
                formed_time: f64::NAN,
                tolerance: spec.tolerance(),
                dt,
                ..Report::default()
            },
        };
        f.assign(law, q, 0.0)?;
        Ok(f)
    }

    /// Each AUV's slot (m) at the current state (a lost AUV's: where it holds).
    pub fn slots(&self) -> &[Vector<D>] {
        &self.slots
    }

    /// Where each AUV ends (m): its slot about the last waypoint, heading along the last leg (a lost
    /// AUV: where it holds; a torpedo's formation past it: its slot); what its arrival is measured
    /// against.
    pub fn final_slots(&self, leader: Option<usize>, out: &mut [Vector<D>]) {
        if self.flies_on && self.report.finished {
            // Past the last waypoint a torpedo's formation flies on: its end is where its slots are.
            out.copy_from_slice(&self.slots);
            return;
        }
        let last = *self.waypoints.last().expect("a formation has waypoints");
        let origin = last
            - leader
                .and_then(|l| self.slot_of[l])
                .map_or(Vector::ZERO, |k| self.final_turn.apply(self.offsets[k]));
        for (i, g) in out.iter_mut().enumerate() {
            *g = match self.slot_of[i] {
                Some(k) => origin + self.final_turn.apply(self.offsets[k]),
                None => self.hold[i],
            };
        }
    }

    /// Whether AUV i still keeps a slot.
    pub fn keeps_slot(&self, i: usize) -> bool {
        self.slot_of[i].is_some()
    }

    /// Slot k's offset in the frame now (m): its shape's, or on its way there while a torpedo's slots
    /// change.
    fn slot_offset(&self, k: usize) -> Vector<D> {
        match self.from.get(k) {
            Some(&a) => a + (self.offsets[k] - a) * self.blend,
            None => self.offsets[k],
        }
    }

    /// How fast (m/s) slot k moves in the frame while a torpedo's slots change.
    fn slot_drift(&self, k: usize) -> Option<Vector<D>> {
        self.from
            .get(k)
            .map(|&a| (self.offsets[k] - a) * (1.0 / self.change.1))
    }

    /// Lays out the shape in force for the AUVs that keep a slot and assigns them to its slots (the
    /// leader to the foremost one, nearest the middle).
    ///
    /// A torpedo's slots do not jump: they are assigned from where each AUV's slot is now (at the
    /// start, from where the AUV is), and each moves from there to its new offset in the frame at
    /// [`Torpedo::reshape_speed`], all of them together, so that on CAPT's assignment their ways in
    /// the frame do not cross (Turpin, Michael & Kumar 2014: synchronised straight ways under the
    /// least sum of squares keep apart).
    fn assign(&mut self, law: &FormationLaw<D>, q: &[Vector<D>], t: f64) -> Result<()> {
        let spec = &law.spec;
        let active: Vec<usize> = (0..q.len()).filter(|&i| self.keeps_slot(i)).collect();
        let layer_spacing = spec.layer_spacing.unwrap_or(self.spacing);
        // Where each AUV's slot is now (m), a torpedo's changes from (at the start: the AUV itself).
        let now: Vec<Vector<D>> = match &law.torpedo {
            Some(_) if !self.offsets.is_empty() => {
                let origin = match spec.leader.and_then(|l| self.slot_of[l].map(|k| (l, k))) {
                    Some((l, k)) => q[l] - self.turn.apply(self.slot_offset(k)),
                    None => self.reference,
                };
                (0..q.len())
                    .map(|i| match self.slot_of[i] {
                        Some(k) => origin + self.turn.apply(self.slot_offset(k)),
                        None => q[i],
                    })
                    .collect()
            }
            _ => q.to_vec(),
        };
        self.offsets = offsets(
            self.shape,
            self.spacing,
            active.len(),
            spec.layers,
            layer_spacing,
            spec.slots.as_deref(),
        );
        let origin = match spec.leader {
            Some(l) => q[l],
            None => self.reference,
        };
        let leader_slot = spec.leader.map(|_| foremost(&self.offsets));
        let origin =
            origin - leader_slot.map_or(Vector::ZERO, |k| self.turn.apply(self.offsets[k]));
        let free: Vec<usize> = (0..self.offsets.len())
            .filter(|&k| Some(k) != leader_slot)
            .collect();
        let followers: Vec<usize> = active
            .iter()
            .copied()
            .filter(|&i| Some(i) != spec.leader)
            .collect();
        let at: Vec<Vector<D>> = free
            .iter()
            .map(|&k| origin + self.turn.apply(self.offsets[k]))
            .collect();
        let from: Vec<Vector<D>> = followers.iter().map(|&i| now[i]).collect();
        let order = if from.is_empty() {
            Vec::new()
        } else {
            assign(&from, &at, |a, b| (a - b).norm())?
        };
        for (&i, &k) in followers.iter().zip(&order) {
            self.slot_of[i] = Some(free[k]);
        }
        if let (Some(l), Some(k)) = (spec.leader, leader_slot) {
            self.slot_of[l] = Some(k);
        }
        if let Some(torpedo) = &law.torpedo {
            // Each slot from where its AUV's slot was (the leader's and any slot without an AUV: its own).
            self.from = self.offsets.clone();
            for (&at, &k) in from.iter().zip(&order) {
                self.from[free[k]] = self.turn.undo(at - origin);
            }
            let farthest = self
                .from
                .iter()
                .zip(&self.offsets)
                .map(|(&a, &b)| (b - a).norm())
                .fold(0.0, f64::max);
            self.change = (t, farthest / torpedo.reshape_speed);
            self.blend = 0.0;
            if farthest <= 1e-9 {
                self.from.clear();
                self.blend = 1.0;
            }
        }
        self.report.assignments.push(t);
        Ok(())
    }

    /// At step `step` (dt s each) with the AUVs truly at `q` (m) and the current `current`: applies the
    /// schedule and the losses due, places every slot, measures the slot errors, and moves the
    /// reference point on to the next step. `p` (m/s) the velocities through the water. Returns whether
    /// the slots were assigned anew (only then do [`Formation::final_slots`] change).
    #[allow(clippy::too_many_arguments)]
    pub fn update(
        &mut self,
        law: &FormationLaw<D>,
        step: u64,
        dt: f64,
        q: &[Vector<D>],
        p: &[Vector<D>],
        current: Option<&Current<D>>,
        obstacles: &[Obstacle<D>],
    ) -> Result<bool> {
        let spec = &law.spec;
        let t = step as f64 * dt;
        let mut changed = false;
        while let Some(r) = spec.schedule.get(self.scheduled).filter(|r| r.time <= t) {
            self.planned = (r.shape, r.spacing.unwrap_or(self.planned.1));
            self.scheduled += 1;
            changed |= !self.narrowed;
        }
        if let Some(narrow) = spec.narrow.filter(|_| step % self.check_every(dt) == 0) {
            // Narrowed at once where the shape does not fit; widened again once it has fitted for
            // WIDEN_AFTER s, so the shape does not change back and forth at the edge.
            let fits = self.fits(law, q.len(), obstacles);
            self.fitting_since = match (fits, self.fitting_since) {
                (false, _) => None,
                (true, None) => Some(t),
                (true, since) => since,
            };
            let narrowed =
                !fits || (self.narrowed && self.fitting_since.is_some_and(|s| t - s < WIDEN_AFTER));
            changed |= narrowed != self.narrowed;
            self.narrowed = narrowed;
            if narrowed {
                self.shape = narrow;
            }
        }
        if changed {
            if !self.narrowed {
                (self.shape, self.spacing) = self.planned;
            }
            self.report
                .reshapes
                .push((t, self.shape.name().to_string()));
        }
        for l in &spec.losses {
            if l.time > t || self.slot_of[l.auv].is_none() {
                continue;
            }
            self.slot_of[l.auv] = None;
            self.hold[l.auv] = q[l.auv];
            changed = true;
        }
        if changed {
            self.assign(law, q, t)?;
        }
        if !self.from.is_empty() {
            self.blend = ((t - self.change.0) / self.change.1).min(1.0);
            if self.blend >= 1.0 {
                self.from.clear();
            }
        }
        // The frame's origin and velocity: the virtual leader's, or where the leading AUV is.
        let drift = |i: usize| current.map_or(Vector::ZERO, |c| c.velocity(q[i], t));
        let (origin, origin_velocity) = match spec.leader {
            Some(l) => {
                let k = self.slot_of[l].expect("the leader keeps its slot");
                (q[l] - self.turn.apply(self.slot_offset(k)), p[l] + drift(l))
            }
            None => (self.reference, Vector::ZERO),
        };
        // Slot errors before the reference moves on: of every AUV for the measures, of the followers
        // for the speed. While a torpedo's slots change, the speed is the slots' to set and the measures
        // are taken from the shape's own slots.
        let (mut worst, mut e_max, mut sum, mut count) = (0.0f64, 0.0f64, 0.0, 0usize);
        for (i, &qi) in q.iter().enumerate() {
            let (slot, shaped) = match self.slot_of[i] {
                Some(k) if Some(i) == spec.leader => (
                    self.reference + self.turn.apply(self.slot_offset(k)),
                    self.reference + self.turn.apply(self.offsets[k]),
                ),
                Some(k) => (
                    origin + self.turn.apply(self.slot_offset(k)),
                    origin + self.turn.apply(self.offsets[k]),
                ),
                None => {
                    self.slots[i] = self.hold[i];
                    continue;
                }
            };
            self.slots[i] = slot;
            let e = (qi - shaped).norm();
            worst = worst.max(e);
            if Some(i) != spec.leader {
                e_max = e_max.max((qi - slot).norm());
            }
            sum += e * e;
            count += 1;
            if let Some(c) = &mut self.coverage {
                c.see(i, qi);
            }
        }
        let rms = if count > 0 {
            (sum / count as f64).sqrt()
        } else {
            0.0
        };
        self.measure(t, dt, rms, worst);
        // The virtual leader's speed and turn for the step ahead.
        let tolerance = spec.tolerance();
        let v0 = law.speed;
        let mut v = v0 * tolerance / tolerance.max(e_max);
        if let Some(t) = &law.torpedo {
            // Never so slow that a slot's AUV could not steer behind it; while the slots change, at
            // the cruising speed their change is reckoned at.
            v = if self.from.is_empty() {
                v.max(t.reference_slowest)
            } else {
                v0
            };
        }
        // How fast the frame may turn with the reference at `v`: a point mass's outer slots at most
        // twice v₀; a torpedo's slots within its speeds and turns (with the slots' own way in the frame
        // while they change).
        let rho = shape::radius(&self.offsets).max(shape::radius(&self.from));
        let moving = (0..self.from.len())
            .filter_map(|k| self.slot_drift(k))
            .map(|d| d.norm())
            .fold(0.0, f64::max);
        let turn_rate = |v: f64| match &law.torpedo {
            Some(t) => law.torpedo_turn_rate(t, v, rho, moving),
            None => v0 / shape::radius(&self.offsets).max(self.spacing),
        };
        let mut omega = 0.0;
        // Past the waypoints it reaches on this step.
        while self.next < self.waypoints.len()
            && (self.waypoints[self.next] - self.reference).norm() <= 1e-9
        {
            self.next += 1;
        }
        if let Some(&w) = self.waypoints.get(self.next) {
            if let Some(want) = heading_to(self.reference, w) {
                let error = wrap(want - self.yaw);
                v *= error.cos().max(0.0);
                if let Some(t) = &law.torpedo {
                    // Its slots cannot stop: the frame turns on the way rather than the reference waiting for it.
                    v = v.max(t.reference_slowest);
                }
                let rate = turn_rate(v);
                omega = match law.torpedo {
                    Some(_) => self.pursuit(law, v),
                    None => error / dt,
                }
                .clamp(-rate, rate);
            }
            let to = w - self.reference;
            let d = to.norm();
            let stride = (v * dt).min(d);
            let velocity = if d > 0.0 {
                to * (stride / d / dt)
            } else {
                Vector::ZERO
            };
            self.report.reference_path_length += stride;
            self.reference += velocity * dt;
            if spec.leader.is_none() {
                self.set_slot_velocities(velocity, omega, origin_velocity, spec.leader);
            } else {
                self.set_slot_velocities(origin_velocity, omega, velocity, spec.leader);
            }
        } else if self.flies_on {
            // A torpedo cannot stop: past the last waypoint its formation flies on, where its AUVs
            // keep their slots (rather than circling round slots at rest, into each other): straight
            // on at the cruising speed while the way ahead is clear for a holding circle's diameter,
            // then round a holding circle its slots can follow, on the side clearer of obstacles.
            self.report.finished = true;
            let (radius, mut v) = self.holding_circle(law, rho);
            if self.holding.is_none()
                && step % self.check_every(dt) == 0
                && !self.clear_ahead(law, 2.0 * radius, rho, obstacles)
            {
                self.holding = Some(self.holding_side(radius, rho, obstacles));
            }
            match self.holding {
                Some(side) => omega = side * (v / radius).min(turn_rate(v)),
                None => v = v0,
            }
            let mut velocity = Vector::ZERO;
            (velocity.0[0], velocity.0[1]) = (v * self.yaw.cos(), v * self.yaw.sin());
            self.reference += velocity * dt;
            self.set_slot_velocities(velocity, omega, velocity, spec.leader);
        } else {
            self.report.finished = true;
            let v = if spec.leader.is_some() {
                origin_velocity
            } else {
                Vector::ZERO
            };
            if law.guidance.is_some() {
                // A planned way's last piece may be short: the frame turns on to the heading its AUVs'
                // arrival is measured at (see `final_slots`).
                let error = wrap(self.final_turn.s.atan2(self.final_turn.c) - self.yaw);
                let rate = turn_rate(v.norm());
                omega = (error / dt).clamp(-rate, rate);
            }
            self.set_slot_velocities(v, omega, Vector::ZERO, spec.leader);
        }
        self.yaw = wrap(self.yaw + omega * dt);
        self.omega = omega;
        self.turn = Turn::by(self.yaw);
        self.report.reference.extend_from_slice(&self.reference.0);
        Ok(changed)
    }

    /// A torpedo formation's frame turn (rad/s) with the reference at `v` (m/s): pure pursuit of the
    /// point L = R π/6 ahead on its way (R the turn radius of the shape in force; two of the pieces
    /// its arcs are sampled in), ω = 2 v sin α / L,
    /// α that point's bearing off the frame's heading. On an arc of radius R this turns the frame at
    /// v/R, steadily, along the arc's tangent; turned toward each sampled piece of the arc in turn, it
    /// would turn in bursts at its fastest and rest between, and the slots' speeds jump with it (a
    /// REMUS's slot keeping rings at that period, its AUVs weaving into each other).
    fn pursuit(&self, law: &FormationLaw<D>, v: f64) -> f64 {
        let reach = law.turn_radius(&self.offsets) * std::f64::consts::PI / 6.0;
        // Nearer the end than L: the last waypoint.
        let aim = self
            .along(false, reach, reach)
            .last()
            .map(|&(at, _)| at)
            .or(self.waypoints.last().copied());
        use std::f64::consts::FRAC_PI_2;
        match aim.and_then(|at| heading_to(self.reference, at)) {
            Some(bearing) if reach > 0.0 => {
                2.0 * v * wrap(bearing - self.yaw).clamp(-FRAC_PI_2, FRAC_PI_2).sin() / reach
            }
            _ => 0.0,
        }
    }

    /// A torpedo formation's holding circle, its slots at most `rho` (m) from the reference point: its
    /// radius R (m) and the reference's speed v (m/s) round it. Its outer slots move at the cruising
    /// speed v₀ (v = v₀ R/(R + ρ)), the speed they flew the way at (and a REMUS's filter lets them fly
    /// at: circled at v₀, the outer slots would ask more than its cruise governor allows and fall ever
    /// further behind), the inner ones at v₀ (R − ρ)/(R + ρ), no slower than the speeds kept in hand
    /// allow (R ≥ ρ (v₀ + lo)/(v₀ − lo)), and R no tighter than the turns of the way.
    fn holding_circle(&self, law: &FormationLaw<D>, rho: f64) -> (f64, f64) {
        let v0 = law.speed;
        let lo = law.torpedo.as_ref().map_or(0.0, |t| law.in_hand(t).0);
        let radius = law
            .turn_radius(&self.offsets)
            .max(law.turn_radius(&self.from))
            .max(rho * (v0 + lo) / (v0 - lo).max(1e-9))
            .max(1e-9);
        (radius, v0 * radius / (radius + rho))
    }

    /// Whether the way straight ahead along the frame's heading is clear for `reach` (m): every point
    /// on it, every half spacing, at least `rho` (m, the farthest slot) and the margin the narrow rule
    /// keeps (half a spacing and the clearance) from every obstacle.
    fn clear_ahead(
        &self,
        law: &FormationLaw<D>,
        reach: f64,
        rho: f64,
        obstacles: &[Obstacle<D>],
    ) -> bool {
        let keep = rho + 0.5 * self.spacing + law.clearance;
        let steps = (reach / (0.5 * self.spacing)).ceil() as usize;
        (0..=steps).all(|k| {
            let mut at = self.reference;
            let d = reach * k as f64 / steps.max(1) as f64;
            (at.0[0], at.0[1]) = (at.0[0] + d * self.turn.c, at.0[1] + d * self.turn.s);
            obstacles.iter().all(|ob| ob.clearance(at) >= keep)
        })
    }

    /// The side (+1 left, −1 right) of the holding circle of `radius` (m) tangent to the frame's heading
    /// at the reference point whose slots, up to `rho` (m) off it, keep the more clearance (m) from
    /// `obstacles`, sampled every π/18 round it.
    fn holding_side(&self, radius: f64, rho: f64, obstacles: &[Obstacle<D>]) -> f64 {
        let clearance = |side: f64| {
            let mut centre = self.reference;
            centre.0[0] -= side * radius * self.turn.s;
            centre.0[1] += side * radius * self.turn.c;
            (0..36)
                .map(|k| {
                    let phi = k as f64 * std::f64::consts::PI / 18.0;
                    let mut at = centre;
                    (at.0[0], at.0[1]) =
                        (at.0[0] + radius * phi.cos(), at.0[1] + radius * phi.sin());
                    obstacles
                        .iter()
                        .map(|ob| ob.clearance(at))
                        .fold(f64::INFINITY, f64::min)
                })
                .fold(f64::INFINITY, f64::min)
                - rho
        };
        if clearance(-1.0) > clearance(1.0) {
            -1.0
        } else {
            1.0
        }
    }

    /// Steps between checks of the way's width: one second's.
    fn check_every(&self, dt: f64) -> u64 {
        ((1.0 / dt).round() as u64).max(1)
    }

    /// Whether the planned shape fits the way here: its slots, with half a spacing round each (and the
    /// required clearance), clear of every obstacle, with the reference point anywhere from the shape's
    /// own length behind to its width plus two spacings ahead along the heading.
    fn fits(&mut self, law: &FormationLaw<D>, n: usize, obstacles: &[Obstacle<D>]) -> bool {
        let spec = &law.spec;
        let (shape, spacing) = self.planned;
        let active = self.slot_of.iter().filter(|k| k.is_some()).count().min(n);
        // The planned layout and how far it reaches behind and ahead, laid out again only when the plan
        // or the AUVs in the formation change.
        if !matches!(&self.fitting, Some(f) if f.0 == (shape, spacing, active)) {
            let layout = |shape, listed| {
                offsets::<D>(
                    shape,
                    spacing,
                    active,
                    spec.layers,
                    spec.layer_spacing.unwrap_or(spacing),
                    listed,
                )
            };
            let o = layout(shape, spec.slots.as_deref());
            let narrow = layout(spec.narrow.unwrap_or(shape), None);
            let length = |o: &[Vector<D>]| {
                o.iter().map(|v| v.0[0]).fold(0.0, f64::max)
                    - o.iter().map(|v| v.0[0]).fold(0.0, f64::min)
            };
            // A torpedo's slots take time to change: ahead also by the way the reference flies while
            // they move from one shape to the other at most.
            let changing = law.torpedo.as_ref().map_or(0.0, |t| {
                law.speed * (shape::radius(&o) + shape::radius(&narrow)) / t.reshape_speed
            });
            let reach = (
                length(&o).max(length(&narrow)) + spacing,
                width(&o) + 2.0 * spacing + changing,
            );
            self.fitting = Some(((shape, spacing, active), o, reach));
        }
        let (_, o, (behind, ahead)) = self.fitting.as_ref().expect("laid out above");
        let (o, behind, ahead) = (o.as_slice(), *behind, *ahead);
        let margin = 0.5 * spacing + law.clearance;
        if law.guidance.is_some() {
            // A planned way bends: the shape is tried along it, on the reference point's track behind
            // and its waypoints ahead, turned to the way's heading there.
            let fits = |(at, turn): (Vector<D>, Turn)| {
                o.iter().all(|&v| {
                    let slot = at + turn.apply(v);
                    obstacles.iter().all(|ob| ob.clearance(slot) >= margin)
                })
            };
            return self
                .along(true, behind, 0.5 * spacing)
                .into_iter()
                .chain(self.along(false, ahead, 0.5 * spacing))
                .all(fits);
        }
        let mut forward = Vector::ZERO;
        (forward.0[0], forward.0[1]) = (self.turn.c, self.turn.s);
        let steps = ((behind + ahead) / (0.5 * spacing)).ceil() as usize;
        (0..=steps).all(|k| {
            let at =
                self.reference + forward * (-behind + k as f64 * (behind + ahead) / steps as f64);
            o.iter().all(|&v| {
                let slot = at + self.turn.apply(v);
                obstacles.iter().all(|ob| ob.clearance(slot) >= margin)
            })
        })
    }

    /// Points (m) on the reference point's track behind it (`behind`, from the reference point itself)
    /// or on its way ahead to the next waypoints, every `every` m up to `reach` m, each with the heading
    /// of its piece of the way (the frame's where the way has not yet moved).
    fn along(&self, behind: bool, reach: f64, every: f64) -> Vec<(Vector<D>, Turn)> {
        let mut out = Vec::new();
        if behind {
            out.push((self.reference, self.turn));
            // Read back from the latest point (where the reference is) only as far as `reach`.
            let mut track = self
                .report
                .reference
                .chunks_exact(D)
                .rev()
                .map(Vector::from_slice);
            if let Some(at) = track.next() {
                walk(at, self.turn, track, true, reach, every, &mut out);
            }
        } else {
            let ahead = self.waypoints[self.next.min(self.waypoints.len())..].iter();
            walk(
                self.reference,
                self.turn,
                ahead.copied(),
                false,
                reach,
                every,
                &mut out,
            );
        }
        out
    }

    /// Every slot's velocity over ground (m/s): the frame's `velocity` and its turn at `omega` (rad/s);
    /// the leader's slot moves with the virtual leader at `leading`.
    fn set_slot_velocities(
        &mut self,
        velocity: Vector<D>,
        omega: f64,
        leading: Vector<D>,
        leader: Option<usize>,
    ) {
        for i in 0..self.slots.len() {
            self.slot_velocity[i] = match self.slot_of[i] {
                None => Vector::ZERO,
                Some(_) if Some(i) == leader => leading,
                Some(k) => {
                    let o = self.turn.apply(self.slot_offset(k));
                    let mut turn = Vector::ZERO;
                    turn.0[0] = -omega * o.0[1];
                    turn.0[1] = omega * o.0[0];
                    match self.slot_drift(k) {
                        Some(d) => velocity + turn + self.turn.apply(d),
                        None => velocity + turn,
                    }
                }
            };
        }
    }

    fn measure(&mut self, t: f64, dt: f64, rms: f64, worst: f64) {
        let r = &mut self.report;
        r.series_rms.push(rms);
        r.series_max.push(worst);
        let formed = worst <= r.tolerance;
        if formed && r.formed_time.is_nan() {
            r.formed_time = t;
            // From the time it formed on.
            self.sum_squares = 0.0;
            self.counted = 0;
            r.slot_error_max = 0.0;
        }
        if formed && r.series_rms.len() > 1 {
            r.time_in_formation += dt;
        }
        self.sum_squares += rms * rms;
        self.counted += 1;
        r.slot_error_max = r.slot_error_max.max(worst);
    }

    /// AUV i's command (m/s²) from the formation law, at `q`, `p` as it knows them (m, m/s; the
    /// swarm's), with neighbours `lists`, in the current's drift `drift` (m/s) at its position, heading
    /// `heading` (rad; read for a torpedo only).
    #[allow(clippy::too_many_arguments)]
    pub fn command(
        &self,
        law: &FormationLaw<D>,
        i: usize,
        q: &[Vector<D>],
        p: &[Vector<D>],
        lists: &Neighbours,
        drift: Vector<D>,
        heading: f64,
    ) -> Vector<D> {
        let g = &law.spec.gains;
        let catch_up = law.speed;
        let error = self.slots[i] - q[i];
        let mut wanted = match &law.torpedo {
            Some(t) => line_of_sight(t, error, self.slot_velocity[i], self.omega),
            None => {
                let pull = error * g.position;
                let n = pull.norm();
                self.slot_velocity[i]
                    + if n > catch_up {
                        pull * (catch_up / n)
                    } else {
                        pull
                    }
            }
        };
        let near = 0.6
            * self
                .spacing
                .min(law.spec.layer_spacing.unwrap_or(self.spacing));
        for &j in lists.of(i) {
            let j = j as usize;
            let apart = q[i] - q[j];
            let d = apart.norm();
            // Not for a torpedo: a velocity asked from its neighbours' errors changes faster than its
            // course and speed loops follow (its slot is its own to keep; the reference waits for it).
            if self.keeps_slot(i)
                && self.keeps_slot(j)
                && g.consensus > 0.0
                && law.torpedo.is_none()
            {
                wanted -= (error * -1.0 + (self.slots[j] - q[j])) * g.consensus;
            }
            if d < near && d > 0.0 {
                // Away from a neighbour too close, harder the closer: v₀ at half the distance.
                wanted += apart * (catch_up * (near / d - 1.0) / d);
            }
        }
        let mut through_water = wanted - drift;
        if let Some(t) = &law.torpedo {
            through_water = turned_toward(t, g.velocity, heading, through_water);
        }
        (through_water - p[i]) * g.velocity
    }

    /// What the formation measured.
    pub fn report(&self) -> Report {
        let mut r = self.report.clone();
        r.slot_error_rms = if self.counted > 0 {
            (self.sum_squares / self.counted as f64).sqrt()
        } else {
            0.0
        };
        r.coverage = self
            .coverage
            .as_ref()
            .map(|c| c.report(self.pattern.clone()));
        r.slot_of = self
            .slot_of
            .iter()
            .map(|s| s.map_or(-1, |k| k as i64))
            .collect();
        r
    }
}

/// The velocity over ground (m/s) a torpedo asks to keep its slot, `error` = slot − position (m) away,
/// the slot moving at `slot_velocity` (m/s): line-of-sight guidance onto the slot's way (it aims at
/// the point `look_ahead` ahead of the slot's foot on its way, Fossen 2021 §12.3) at a speed scheduled
/// on the along-track error, |ṡ| + e_along/(2 T_c) within [slowest, fastest] (T_c = [`COURSE_TIME`]);
/// at a slot at rest, straight for it. Never zero, never backwards: it cannot stop or slide.
fn line_of_sight<const D: usize>(
    t: &Torpedo,
    error: Vector<D>,
    slot_velocity: Vector<D>,
    omega: f64,
) -> Vector<D> {
    let v = slot_velocity.norm();
    let (along, aim) = if v > 1e-9 {
        let ahead = slot_velocity * (1.0 / v);
        let along = error.dot(ahead);
        // Along the chord to the point Δ ahead on the slot's way, which turns with the frame: off its
        // tangent by half the turn made over Δ (aimed along the tangent, the AUV would keep Δ²/2r
        // outside a slot turning on a circle of radius r).
        let (s, c) = (0.5 * omega * t.look_ahead / v).sin_cos();
        let mut chord = ahead;
        (chord.0[0], chord.0[1]) = (
            c * ahead.0[0] - s * ahead.0[1],
            s * ahead.0[0] + c * ahead.0[1],
        );
        (along, error - ahead * along + chord * t.look_ahead)
    } else {
        (error.norm(), error)
    };
    // The along-track loop as slow again as the course loop: its speed changes by at most 0.1 m/s².
    let speed = (v + along / (2.0 * COURSE_TIME)).clamp(t.slowest, t.fastest);
    let n = aim.norm();
    if n > 1e-9 {
        aim * (speed / n)
    } else {
        slot_velocity * (speed / v.max(1e-9))
    }
}

/// The velocity (m/s) a torpedo heading `heading` (rad) asks instead of `wanted`, under a law whose
/// velocity gain is `k_v` (1/s): at `wanted`'s speed (no less than its slowest), turned from its heading toward
/// `wanted`'s direction so that it turns at e_ψ/[`HEADING_TIME`], at most at `t.turn_rate`. Asked
/// straight, a velocity behind it would slow it through rest (a point mass's way round), where its
/// fins no longer steer it, and one far off its course would wind its heading reference up past what
/// its heading loop (time constant about 3 s) follows.
fn turned_toward<const D: usize>(
    t: &Torpedo,
    k_v: f64,
    heading: f64,
    wanted: Vector<D>,
) -> Vector<D> {
    let w = wanted.0[0].hypot(wanted.0[1]);
    if w < 1e-9 || k_v <= 0.0 {
        return wanted;
    }
    let want = wanted.0[1].atan2(wanted.0[0]);
    let rate = (wrap(want - heading) / HEADING_TIME).clamp(-t.turn_rate, t.turn_rate);
    // Under u = k_v (v − p) a velocity asked δ off the heading turns it at about k_v δ.
    let toward = heading + rate / k_v;
    let speed = w.max(t.slowest);
    let mut out = wanted;
    (out.0[0], out.0[1]) = (speed * toward.cos(), speed * toward.sin());
    out
}

/// The time (s) the slot keeping's cross-track and along-track loops are reckoned on: twice the
/// torpedo's heading loop's (the REMUS's slowest heading poles are at −0.33 1/s, docs/vehicles.md).
const COURSE_TIME: f64 = 6.0;

/// The time (s) in which a torpedo is asked to turn its heading onto the course it wants: its heading
/// loop's slowest time constant (about 3 s). Asked more slowly, the turn adds a lag of its own inside
/// the cross-track loop, which rings where the slots turn (6 s: 4 of 8 random worlds succeed without
/// the filter, `benchmarks/formation_trial.py --vehicle remus100 --worlds 8 --seed 11`; 3 s: 6 of 8).
const HEADING_TIME: f64 = 3.0;

/// `way` with each inner corner rounded by an arc of radius `radius` (m), or the largest that fits
/// half of each leg beside it, sampled at most π/12 apart; in 3-D the arc's points are at the
/// corner's depth. Unchanged where `radius` is 0.
fn fillet<const D: usize>(way: &[Vector<D>], radius: f64) -> Vec<Vector<D>> {
    if radius <= 0.0 || way.len() < 3 {
        return way.to_vec();
    }
    let flat = |v: Vector<D>| {
        let mut f = v;
        if D == 3 {
            f.0[2] = 0.0;
        }
        f
    };
    let mut out = vec![way[0]];
    for k in 1..way.len() - 1 {
        let (a, b) = (flat(way[k] - way[k - 1]), flat(way[k + 1] - way[k]));
        let (la, lb) = (a.norm(), b.norm());
        let (a, b) = (a * (1.0 / la.max(1e-12)), b * (1.0 / lb.max(1e-12)));
        let cross = a.0[0] * b.0[1] - a.0[1] * b.0[0];
        let theta = cross.atan2(a.dot(b));
        if la < 1e-9 || lb < 1e-9 || theta.abs() < 1e-6 || theta.abs() > std::f64::consts::PI - 1e-6
        {
            out.push(way[k]);
            continue;
        }
        let tangent = (radius * (theta.abs() / 2.0).tan()).min(0.5 * la.min(lb));
        let r = tangent / (theta.abs() / 2.0).tan();
        let start = way[k] - a * tangent;
        // The arc's centre is r to the side it turns toward.
        let mut normal = Vector::ZERO;
        (normal.0[0], normal.0[1]) = (-a.0[1] * theta.signum(), a.0[0] * theta.signum());
        let centre = start + normal * r;
        let n = ((theta.abs() / (std::f64::consts::PI / 12.0)).ceil() as usize).max(1);
        for j in 0..=n {
            let phi = theta * j as f64 / n as f64;
            let (c, s) = (phi.cos(), phi.sin());
            let from = start - centre;
            let mut p = centre;
            p.0[0] += c * from.0[0] - s * from.0[1];
            p.0[1] += s * from.0[0] + c * from.0[1];
            out.push(p);
        }
    }
    out.push(way[way.len() - 1]);
    out
}

/// Points (m) along the way from `from` through `points`, every `every` m up to `reach` m, each with the
/// heading its piece of the way is flown in (`backward`: the points are older, the way flown toward
/// `from`), pushed on `out`; `turn` where no piece has a heading yet.
fn walk<const D: usize>(
    mut from: Vector<D>,
    mut turn: Turn,
    points: impl Iterator<Item = Vector<D>>,
    backward: bool,
    reach: f64,
    every: f64,
    out: &mut Vec<(Vector<D>, Turn)>,
) {
    let (mut walked, mut next) = (0.0, every);
    for to in points {
        let piece = (to - from).norm();
        let (a, b) = if backward { (to, from) } else { (from, to) };
        if let Some(yaw) = heading_to(a, b) {
            turn = Turn::by(yaw);
        }
        while next <= walked + piece && next <= reach {
            out.push((from + (to - from) * ((next - walked) / piece), turn));
            next += every;
        }
        walked += piece;
        from = to;
        if walked > reach {
            break;
        }
    }
}

/// The heading (rad) from `a` to `b` in the horizontal plane; None if `b` is straight above or at `a`.
fn heading_to<const D: usize>(a: Vector<D>, b: Vector<D>) -> Option<f64> {
    let (dx, dy) = (b.0[0] - a.0[0], b.0[1] - a.0[1]);
    (dx.hypot(dy) > 1e-9).then(|| dy.atan2(dx))
}

/// An angle (rad) in [−π, π).
fn wrap(a: f64) -> f64 {
    (a + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI
}

/// The foremost slot of `o`, nearest the middle among those.
fn foremost<const D: usize>(o: &[Vector<D>]) -> usize {
    (0..o.len())
        .min_by(|&a, &b| {
            let key = |k: usize| (-o[k].0[0], o[k].0[1].abs());
            key(a)
                .partial_cmp(&key(b))
                .unwrap_or(std::cmp::Ordering::Equal)
        })
        .unwrap_or(0)
}
