//! Safety and performance measures, accumulated at every step (not only at recorded frames), so a close
//! pass between two frames is never missed.
//!
//! **Collisions between steps.** A collision is counted when the motion over a step, not only the state
//! it reaches, comes closer than required: each AUV's segment from its last position to its new one
//! against every obstacle it passes (the obstacle's own motion over the step taken off), and each pair's
//! relative segment against the separation. An AUV at 9 m/s stepping 4.5 m through a 2 m wall is counted.
//! The smallest clearance and separation are those of the states reached. **Tolerance.** A distance
//! counts as closer than required only when it is short of it by more than [`TOLERANCE`]: no rounding
//! reaches that (single precision, as ORCA flies, rounds positions 10 km out by under 1 mm), so two
//! AUVs held at exactly the separation are not counted again at every step.

use crate::connectivity::algebraic_connectivity;
use crate::navigation::Navigation;
use crate::neighbors::{closest_pair, Neighbours};
use crate::obstacles::{Geometry, Obstacle};
use crate::parallel;
use crate::safety::Intervention;
use crate::vector::Vector;
use crate::world::World;
use serde::Serialize;

/// At most this many collisions are recorded with who, where and when (all are counted).
pub const RECORDED_COLLISIONS: usize = 100;

/// How far (m) short of a required distance a distance must be to count as a collision.
pub const TOLERANCE: f64 = 1e-3;

/// One agent's measures so far. Times in s, distances in m.
#[derive(Clone, Copy, Debug)]
pub struct AgentRecord {
    /// Smallest signed distance δ to any obstacle surface (m), against each obstacle where it is at that
    /// time; +∞ without obstacles. With many obstacles
    /// only those within reach of the obstacle terms are measured, so a clearance larger than that
    /// reach may read as +∞.
    pub min_clearance: f64,
    /// When that smallest clearance happened (s).
    pub min_clearance_time: f64,
    /// Which obstacle it was (index), or -1 without obstacles.
    pub min_clearance_obstacle: i64,
    /// First time within the safe radius of its goal (s), NaN if never.
    pub arrival_time: f64,
    /// Whether it is within the safe radius of its goal at the state measured last (at the end of a run:
    /// whether it is in then; one that arrived can have been pushed out since).
    pub inside: bool,
    /// Distance travelled over ground (m), through the water plus the current's drift.
    pub path_length: f64,
    /// Control effort `Σ_k ‖u_k‖² dt` (m²/s³).
    pub control_effort: f64,
    /// Collisions with obstacles: the times the AUV came closer than the required clearance to an
    /// obstacle surface (counted when it starts; one per approach, not per step).
    pub obstacle_collisions: u64,
    /// Steps at which the safety filter changed the AUV's control; at which its neighbour constraints
    /// had to give way; at which every constraint had to.
    pub filter_adjusted: u64,
    pub filter_neighbours_relaxed: u64,
    pub filter_all_relaxed: u64,
    /// Whether the AUV is closer than the required clearance to some obstacle now.
    touching: bool,
    /// Its smallest clearance (m) at the state measured last, when [`Metrics::frame_next`] asked for it;
    /// NaN where every obstacle was known far, with no smaller clearance than `clearance_floor` (m).
    clearance_now: f64,
    clearance_floor: f64,
    /// The obstacle and clearance (m) of a collision that starts at this step.
    onset: Option<(u32, f64)>,
    /// How far (m) the AUV may be from `far_from` (its first D coordinates, m) with every obstacle
    /// still far from it (see [`Metrics::observe_state`]); −∞ when not known.
    far: f64,
    far_from: [f64; 3],
    /// Its smallest clearance (m) at a recorded frame's position `seen_from` (first D coordinates, m),
    /// −∞ when none is known: among fixed discs and spheres, its clearance anywhere is at least that
    /// less the distance from there (see [`Metrics::observe_frame`]).
    seen: f64,
    seen_from: [f64; 3],
}

impl Default for AgentRecord {
    fn default() -> Self {
        AgentRecord {
            min_clearance: f64::INFINITY,
            min_clearance_time: f64::NAN,
            min_clearance_obstacle: -1,
            arrival_time: f64::NAN,
            inside: false,
            path_length: 0.0,
            control_effort: 0.0,
            obstacle_collisions: 0,
            filter_adjusted: 0,
            filter_neighbours_relaxed: 0,
            filter_all_relaxed: 0,
            touching: false,
            clearance_now: f64::INFINITY,
            clearance_floor: f64::NEG_INFINITY,
            onset: None,
            far: f64::NEG_INFINITY,
            far_from: [0.0; 3],
            seen: f64::NEG_INFINITY,
            seen_from: [0.0; 3],
        }
    }
}

/// The step a state was reached by: dt (s), velocities p (m/s), the current's drift (m/s) if any, the
/// controls u (m/s²) applied, and the positions (m) it started from, each one per agent.
pub type Step<'a, const D: usize> = (
    f64,
    &'a [Vector<D>],
    Option<&'a [Vector<D>]>,
    &'a [Vector<D>],
    &'a [Vector<D>],
);

/// Who collided: two AUVs, or an AUV and an obstacle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Collided {
    Agents(u32, u32),
    Obstacle { agent: u32, obstacle: u32 },
}

/// One collision: who, when it started (s), where (the AUV's position, m; for two AUVs, the first's)
/// and how close (m: the distance between the centres, or the clearance).
#[derive(Clone, Debug, PartialEq)]
pub struct Collision {
    pub who: Collided,
    pub t: f64,
    pub position: Vec<f64>,
    pub distance: f64,
}

/// Per-agent and swarm-wide measures of a run so far.
#[derive(Clone, Debug, Default)]
pub struct Metrics {
    pub agents: Vec<AgentRecord>,
    /// Collisions between AUVs: the times two came closer than the required separation (counted when
    /// it starts).
    pub pair_collisions: u64,
    /// The first [`RECORDED_COLLISIONS`] collisions of either kind, in time order.
    pub collisions: Vec<Collision>,
    /// The pairs (i < j) closer than the required separation now, sorted.
    too_close: Vec<(u32, u32)>,
    /// Smallest distance between two agents (m), searched beyond the proximity range while no pair was
    /// within it; +∞ with fewer than two agents.
    pub min_separation: f64,
    pub min_separation_time: f64,
    /// The pair (i, j), i < j, at the smallest separation; (-1, -1) if none.
    pub min_separation_pair: (i64, i64),
    /// Time series, one entry per recorded frame.
    pub series: Series,
    components: UnionFind,
    /// The proximity graph of the last frame measured, with its components and λ₂.
    graph: LastGraph,
    /// Each AUV's speed (m/s) at the frame being measured.
    speeds: Vec<f64>,
    /// Whether the next state measured is recorded as a frame: its measure then also takes each AUV's
    /// smallest clearance, which the frame's series reads.
    pub(crate) frame_next: bool,
    /// The time (s) of the state whose smallest clearances the agents' records hold; NaN if none.
    clearances_at: f64,
}

/// The proximity graph of the last frame measured, its component count and its λ₂, which depend on its
/// edges only: a frame whose graph has not changed (the usual case from one frame to the next) takes
/// them as they were, the same values without the eigenvalue problem.
#[derive(Clone, Debug, Default)]
struct LastGraph {
    /// The number of agents it was taken over; None before the first frame.
    agents: Option<usize>,
    /// The neighbour search's storage it was taken from ([`Neighbours::raw`]): agent i's neighbours are
    /// `ids[offsets[i]..offsets[i] + lens[i]]`. The same storage again is the same graph, told by three
    /// comparisons of whole arrays.
    offsets: Vec<usize>,
    lens: Vec<u32>,
    ids: Vec<u32>,
    components: usize,
    connectivity: f64,
}

impl LastGraph {
    /// Agent i's neighbours in this graph.
    fn of(&self, i: usize) -> &[u32] {
        if self.lens.is_empty() {
            return &[];
        }
        let start = self.offsets[i];
        &self.ids[start..start + self.lens[i] as usize]
    }

    /// Whether `neighbours` over `n` agents is this graph.
    fn is(&self, neighbours: &Neighbours, n: usize) -> bool {
        if self.agents != Some(n) {
            return false;
        }
        let (offsets, lens, ids) = neighbours.raw();
        if offsets == self.offsets && lens == self.lens && ids == self.ids {
            return true;
        }
        // Element by element: the lists are short, shorter than a call of memcmp is worth.
        (0..n).all(|i| {
            let (now, then) = (neighbours.of(i), self.of(i));
            now.len() == then.len() && now.iter().zip(then).all(|(a, b)| a == b)
        })
    }

    fn remember(
        &mut self,
        neighbours: &Neighbours,
        n: usize,
        components: usize,
        connectivity: f64,
    ) {
        let (offsets, lens, ids) = neighbours.raw();
        self.agents = Some(n);
        self.offsets.clear();
        self.offsets.extend_from_slice(offsets);
        self.lens.clear();
        self.lens.extend_from_slice(lens);
        self.ids.clear();
        self.ids.extend_from_slice(ids);
        (self.components, self.connectivity) = (components, connectivity);
    }
}

/// Swarm-wide measures at each recorded frame, serialized as its [`Series::columns`].
#[derive(Clone, Debug, Default)]
pub struct Series {
    pub t: Vec<f64>,
    /// Smallest clearance over all agents and obstacles (m).
    pub min_clearance: Vec<f64>,
    /// Smallest separation between neighbours (m); +∞ if no pair is within range.
    pub min_separation: Vec<f64>,
    /// Connected components of the proximity graph (edges between agents closer than the range).
    pub components: Vec<u32>,
    /// Olfati-Saber's deviation energy `Σ_edges (‖q_j − q_i‖ − d)² / (|E| + 1)` (m²); NaN without formation.
    pub deviation_energy: Vec<f64>,
    /// Number of agents that have arrived so far.
    pub arrived: Vec<u32>,
    /// SwarmLab's order: the mean cosine of the angle between neighbours' velocities (1: all aligned);
    /// NaN without a moving pair of neighbours.
    pub order: Vec<f64>,
    /// SwarmLab's safety: the fraction of all pairs of AUVs closer than the required separation.
    pub close_pairs: Vec<f64>,
    /// The algebraic connectivity λ₂ of the proximity graph (see [`crate::connectivity`]); NaN where it
    /// is not computed (fewer than 2 or more than 5,000 AUVs).
    pub connectivity: Vec<f64>,
    /// Collisions of either kind so far.
    pub collisions: Vec<u64>,
    /// With drifting navigation, the mean over the AUVs of the error of their position estimates (m);
    /// empty without.
    pub navigation_error: Vec<f64>,
}

/// One column of a [`Series`], borrowed.
#[derive(Clone, Copy, Debug)]
pub enum Column<'a> {
    F64(&'a [f64]),
    U32(&'a [u32]),
    U64(&'a [u64]),
}

impl Series {
    /// Room for `frames` more frames in every column (a run that records every step grows them
    /// once, not by doubling).
    pub fn reserve(&mut self, frames: usize) {
        let Series {
            t,
            min_clearance,
            min_separation,
            components,
            deviation_energy,
            arrived,
            order,
            close_pairs,
            connectivity,
            collisions,
            navigation_error: _,
        } = self;
        for column in [
            t,
            min_clearance,
            min_separation,
            deviation_energy,
            order,
            close_pairs,
            connectivity,
        ] {
            column.reserve(frames);
        }
        components.reserve(frames);
        arrived.reserve(frames);
        collisions.reserve(frames);
    }

    /// Each column under its reported name (with its unit), in order; `navigation_error_m` only when
    /// it has values.
    pub fn columns(&self) -> Vec<(&'static str, Column<'_>)> {
        let mut columns = vec![
            ("t", Column::F64(&self.t)),
            ("min_clearance_m", Column::F64(&self.min_clearance)),
            ("min_separation_m", Column::F64(&self.min_separation)),
            ("components", Column::U32(&self.components)),
            ("deviation_energy_m2", Column::F64(&self.deviation_energy)),
            ("arrived", Column::U32(&self.arrived)),
            ("order", Column::F64(&self.order)),
            ("close_pairs", Column::F64(&self.close_pairs)),
            ("connectivity", Column::F64(&self.connectivity)),
            ("collisions", Column::U64(&self.collisions)),
        ];
        if !self.navigation_error.is_empty() {
            columns.push(("navigation_error_m", Column::F64(&self.navigation_error)));
        }
        columns
    }
}

impl Serialize for Series {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeStruct;
        let columns = self.columns();
        let mut out = serializer.serialize_struct("Series", columns.len())?;
        for (name, column) in columns {
            match column {
                Column::F64(values) => out.serialize_field(name, values)?,
                Column::U32(values) => out.serialize_field(name, values)?,
                Column::U64(values) => out.serialize_field(name, values)?,
            }
        }
        out.end()
    }
}

impl Metrics {
    pub fn new(n: usize) -> Self {
        Metrics {
            agents: vec![AgentRecord::default(); n],
            pair_collisions: 0,
            collisions: Vec::new(),
            too_close: Vec::new(),
            min_separation: f64::INFINITY,
            min_separation_time: f64::NAN,
            min_separation_pair: (-1, -1),
            series: Series::default(),
            components: UnionFind::default(),
            graph: LastGraph::default(),
            speeds: Vec::new(),
            frame_next: false,
            clearances_at: f64::NAN,
        }
    }

    /// One field of every agent's record, in agent order.
    pub fn per_agent<T>(&self, field: impl Fn(&AgentRecord) -> T) -> Vec<T> {
        self.agents.iter().map(field).collect()
    }

    /// Measures the state at time t: clearances, arrivals and separations, and, with `step` = (dt (s),
    /// the velocities p reached through the water, the current's drift c (m/s, None in still water), the
    /// control u applied), the step that led to it: path length (over ground, ‖p + c‖ dt) and control
    /// effort. In parallel for large swarms; each agent's record depends only on its own data,
    /// and ties in the separation go to the lowest pair, so the result does not depend on the thread
    /// count.
    #[allow(clippy::too_many_arguments)]
    pub fn observe_state<const D: usize>(
        &mut self,
        world: &World<D>,
        obstacles: &[Obstacle<D>],
        t: f64,
        q: &[Vector<D>],
        goals: &[Vector<D>],
        neighbours: &Neighbours,
        step: Option<Step<'_, D>>,
    ) {
        let safe2 = world.safe_radius * world.safe_radius;
        // Without a [safety] table nothing is a collision.
        let (separation, clearance) = world
            .safety
            .as_ref()
            .map_or((0.0, f64::NEG_INFINITY), |s| (s.separation, s.clearance));
        let touch = clearance - TOLERANCE;
        let exact = self.frame_next;
        let moving = world.has_moving_obstacles();
        // Fixed discs or spheres that are every AUV's near obstacles wherever it is: see `far` below.
        let everywhere = world.obstacles.near_everywhere();
        let remembers = !moving && everywhere;
        self.clearances_at = if exact { t } else { f64::NAN };
        parallel::for_each_mut(&mut self.agents, 256, |i, record| {
            let qi = q[i];
            if let Some((dt, p, drift, u, _)) = step {
                let ground = drift.map_or(p[i], |c| p[i] + c[i]);
                record.path_length += dt * ground.norm();
                record.control_effort += dt * u[i].norm_squared();
            }
            let mut closest_touch: Option<(u32, f64)> = None;
            // A lower bound (m) on every near obstacle's clearance at qi less its own motion over the
            // step, while every clearance is a distance (−∞ otherwise): see `swept_touch`.
            let mut lower = f64::INFINITY;
            // With a frame to record: the smallest clearance now.
            let mut now = f64::INFINITY;
            let near = world.obstacles.near(qi);
            // An obstacle is far when it takes the first `continue` below: it neither lowers the
            // smallest clearance nor touches, and leaves `lower` at `least`, which only such a lowering
            // changes. While every obstacle is far, each stays so until the AUV has moved (from where
            // it was then) by the least of their centre distances less `reach` (with room for
            // rounding): `record.far`. Within that, the search below would find what it found then.
            let at = &record.far_from[..D];
            let remembers = remembers && !near.is_empty();
            let away = if remembers {
                (qi - Vector(std::array::from_fn(|a| at[a]))).norm()
            } else {
                f64::INFINITY
            };
            let far = away < record.far;
            // What the search below finds for `record.far`: −∞ once an obstacle is not far.
            let mut margin = f64::INFINITY;
            if far {
                lower = record.min_clearance.max(clearance);
                // The frame's measure finds the clearance now itself (NaN: not taken here) where it
                // may be less than each obstacle's distance then, less the way since.
                now = f64::NAN;
                record.clearance_floor = lower + record.far - away;
            }
            for &k in if far { &[][..] } else { near } {
                let obstacle = &obstacles[k as usize];
                let moved = match step {
                    Some((dt, ..)) if moving => obstacle.velocity.norm() * dt,
                    _ => 0.0,
                };
                // For a disc, only a centre distance below (R + the larger of the current minimum and
                // the required clearance) matters: compare squares first and take the root only then.
                if let Some((centre, radius)) = obstacle.shape.round() {
                    let least = record.min_clearance.max(clearance);
                    let reach = least + radius;
                    let d2 = (qi - centre).norm_squared();
                    if reach > 0.0 && d2 >= reach * reach {
                        lower = lower.min(least - moved);
                        if remembers {
                            let d = d2.sqrt();
                            let rounding = 1e-12 * (d + reach + largest(qi) + largest(centre));
                            margin = margin.min(d - reach - rounding - SKIP_MARGIN);
                        }
                        // Nor does it lower the clearance now unless it is nearer than R plus that
                        // (with room for rounding).
                        let reach_now = now + radius;
                        if exact && !(reach_now > 0.0 && d2 > reach_now * reach_now * (1.0 + 1e-9))
                        {
                            now = now.min(obstacle.clearance(qi));
                        }
                        continue;
                    }
                } else if !obstacle.shape.clearance_is_distance() {
                    lower = f64::NEG_INFINITY;
                }
                margin = f64::NEG_INFINITY;
                let c = obstacle.clearance(qi);
                now = now.min(c);
                lower = lower.min(c - moved);
                if c < record.min_clearance {
                    record.min_clearance = c;
                    record.min_clearance_time = t;
                    record.min_clearance_obstacle = k as i64;
                }
                if c < touch && closest_touch.map_or(true, |(_, best)| c < best) {
                    closest_touch = Some((k, c));
                }
            }
            record.clearance_now = now;
            if remembers && !far {
                record.far = margin;
                record.far_from[..D].copy_from_slice(&qi.0);
            }
            let touching = closest_touch.is_some();
            // Without a required clearance (touch = −∞) nothing on the way can touch: no search.
            if let Some((dt, .., from)) = step.filter(|_| touch > f64::NEG_INFINITY) {
                // The motion over the step: it may pass through what neither end touches. A clearance
                // that is a distance changes by at most the distance moved, so a step that starts and
                // ends among the same obstacles (one lookup each way) and keeps more than that from each
                // of them cannot touch one on the way: its search is skipped, with the same result.
                let way = (qi - from[i]).norm();
                let clear = lower - way > touch + SKIP_MARGIN
                    && way <= sweep_spacing(touch)
                    && (everywhere || same(world.obstacles.near(from[i]), near));
                let swept = if clear {
                    None
                } else {
                    swept_touch(world, obstacles, from[i], qi, dt, touch)
                };
                if let Some(swept) = swept {
                    if closest_touch.map_or(true, |(_, best)| swept.1 < best) {
                        closest_touch = Some(swept);
                    }
                }
            }
            record.onset = closest_touch.filter(|_| !record.touching);
            record.touching = touching;
            if record.onset.is_some() {
                record.obstacle_collisions += 1;
            }
            record.inside = (qi - goals[i]).norm_squared() <= safe2;
            if record.arrival_time.is_nan() && record.inside {
                record.arrival_time = t;
            }
        });
        let from = step.map(|(.., from)| from);
        self.record_collisions(t, q, from, neighbours, world.sensing_range(), separation);
        // The first agent at the smallest separation has its closest neighbour at a higher index (a lower
        // one would come first), so this is the lowest pair at that separation.
        let (mut s2, mut first) = (f64::INFINITY, 0);
        for i in 0..q.len() {
            let nearest = neighbours.nearest_squared(i);
            if nearest < s2 {
                (s2, first) = (nearest, i);
            }
        }
        if let Some(j) = neighbours.closest(first, q) {
            let s = s2.sqrt();
            if s < self.min_separation {
                self.min_separation = s;
                self.min_separation_time = t;
                self.min_separation_pair = (first as i64, j as i64);
            }
        } else {
            // No pair within the lists' range now: while none ever came closer, the closest pair is
            // searched beyond it, so that a layout spread wider than the range is measured too.
            let range = world.sensing_range();
            if self.min_separation >= range {
                if let Some((i, j, s)) = closest_pair(q, range) {
                    if s < self.min_separation {
                        self.min_separation = s;
                        self.min_separation_time = t;
                        self.min_separation_pair = (i as i64, j as i64);
                    }
                }
            }
        }
    }

    /// Counts the pairs of AUVs that have just come closer than `separation` (m), at the state reached
    /// or on the way to it from `from` (their relative motion over the step), and records the
    /// collisions that start at time t. The neighbour lists (of range `range`, m, at least the
    /// separation) hold every pair near enough at the end of a step of ordinary length; after a longer
    /// one, the pairs are searched again.
    fn record_collisions<const D: usize>(
        &mut self,
        t: f64,
        q: &[Vector<D>],
        from: Option<&[Vector<D>]>,
        neighbours: &Neighbours,
        range: f64,
        separation: f64,
    ) {
        let limit = (separation - TOLERANCE).max(0.0);
        if limit > 0.0 {
            self.record_pair_collisions(t, q, from, neighbours, range, limit);
        }
        // In agent order, after the pairs: the same order on any thread.
        for (i, qi) in q.iter().enumerate() {
            if let Some((k, c)) = self.agents[i].onset {
                let who = Collided::Obstacle {
                    agent: i as u32,
                    obstacle: k,
                };
                self.record(who, t, qi, c);
            }
        }
    }

    /// The pairs' part of [`Self::record_collisions`], for a separation less its tolerance of `limit` > 0
    /// (m): no pair is ever closer than 0.
    fn record_pair_collisions<const D: usize>(
        &mut self,
        t: f64,
        q: &[Vector<D>],
        from: Option<&[Vector<D>]>,
        neighbours: &Neighbours,
        range: f64,
        limit: f64,
    ) {
        let limit2 = limit * limit;
        let moved = from.map_or(0.0, |from| {
            q.iter()
                .zip(from)
                .map(|(a, b)| (*a - *b).norm())
                .fold(0.0, f64::max)
        });
        // A pair closer than the separation during the step is at most the separation plus both
        // displacements apart at its end.
        let reach = limit + 2.0 * moved;
        let searched;
        // A crowd beyond the cell list's limit at this reach (a long step in a dense swarm) is searched
        // pair by pair: every pair is still tested.
        let mut every_pair = false;
        let lists = if from.is_some() && reach > range {
            let mut found = Neighbours::default();
            every_pair = crate::neighbors::CellList::default()
                .build(q, reach, &mut found)
                .is_some();
            searched = found;
            &searched
        } else {
            neighbours
        };
        let mut now = Vec::new();
        let mut closest = Vec::new();
        for i in 0..q.len() {
            if !every_pair && lists.nearest_squared(i) >= reach * reach {
                continue;
            }
            let candidates: Box<dyn Iterator<Item = usize>> = if every_pair {
                Box::new(i + 1..q.len())
            } else {
                Box::new(lists.of(i).iter().map(|&j| j as usize))
            };
            for j in candidates {
                if j <= i {
                    continue;
                }
                let end = q[j] - q[i];
                let d2 = match from {
                    Some(from) => segment_distance_squared(from[j] - from[i], end),
                    None => end.norm_squared(),
                };
                if d2 < limit2 {
                    now.push((i as u32, j as u32));
                    closest.push(d2.sqrt());
                }
            }
        }
        for (&(i, j), &d) in now.iter().zip(&closest) {
            if self.too_close.binary_search(&(i, j)).is_err() {
                self.pair_collisions += 1;
                self.record(Collided::Agents(i, j), t, &q[i as usize], d);
            }
        }
        // Still too close at the end of the step: a pair that only passed close stays no closer.
        self.too_close = now
            .into_iter()
            .filter(|&(i, j)| (q[j as usize] - q[i as usize]).norm_squared() < limit2)
            .collect();
    }

    fn record<const D: usize>(&mut self, who: Collided, t: f64, at: &Vector<D>, distance: f64) {
        if self.collisions.len() < RECORDED_COLLISIONS {
            self.collisions.push(Collision {
                who,
                t,
                position: at.0.to_vec(),
                distance,
            });
        }
    }

    /// Counts what the safety filter did to each AUV's control at this step.
    pub fn observe_filter(&mut self, interventions: &[Intervention]) {
        for (record, what) in self.agents.iter_mut().zip(interventions) {
            match what {
                Intervention::None => {}
                Intervention::Adjusted => record.filter_adjusted += 1,
                Intervention::NeighboursRelaxed => record.filter_neighbours_relaxed += 1,
                Intervention::AllRelaxed => record.filter_all_relaxed += 1,
            }
        }
    }

    /// Collisions of either kind so far.
    pub fn collision_count(&self) -> u64 {
        self.pair_collisions
            + self
                .agents
                .iter()
                .map(|a| a.obstacle_collisions)
                .sum::<u64>()
    }

    /// Appends the swarm-wide measures of a recorded frame.
    #[allow(clippy::too_many_arguments)]
    pub fn observe_frame<const D: usize>(
        &mut self,
        world: &World<D>,
        obstacles: &[Obstacle<D>],
        t: f64,
        q: &[Vector<D>],
        p: &[Vector<D>],
        neighbours: &Neighbours,
        lattice_spacing: Option<f64>,
        navigation: Option<&Navigation<D>>,
    ) {
        let separation = world.safety.as_ref().map_or(0.0, |s| s.separation);
        let mut min_clearance = f64::INFINITY;
        let taken = self.clearances_at == t;
        if taken {
            // Taken by the state's measure, over the same obstacles, except where it knew every
            // obstacle far (NaN): those AUVs are searched below.
            min_clearance = self
                .agents
                .iter()
                .map(|a| a.clearance_now)
                .filter(|c| !c.is_nan())
                .fold(min_clearance, f64::min);
        }
        // Among fixed discs and spheres that are every AUV's near obstacles, an AUV's clearance is the
        // least distance to them less their radii, which changes by at most the distance moved: its
        // clearance at a frame bounds it at the next ones from below (less room for rounding), so an
        // AUV whose bound is not below the smallest clearance so far need not be searched.
        let rigid = taken
            && !world.has_moving_obstacles()
            && world.obstacles.near_everywhere()
            && obstacles.iter().all(|o| o.shape.round().is_some());
        for (i, &qi) in q.iter().enumerate() {
            let agent = &mut self.agents[i];
            if taken && !agent.clearance_now.is_nan() {
                if rigid {
                    agent.seen = agent.clearance_now;
                    agent.seen_from[..D].copy_from_slice(&qi.0);
                }
                continue;
            }
            let mut floor = agent.clearance_floor;
            if rigid && agent.seen > f64::NEG_INFINITY {
                let from = Vector(std::array::from_fn(|a| agent.seen_from[a]));
                let rounding = 1e-12 * (agent.seen.abs() + largest(qi) + largest(from));
                let bound = agent.seen - (qi - from).norm() - rounding - SKIP_MARGIN;
                floor = floor.max(bound);
            }
            let search = floor < min_clearance;
            if taken && !search {
                continue;
            }
            // With `rigid`, this AUV's own smallest clearance is found (each disc against its own
            // smallest so far) to bound it at the next frames; else each disc only against the
            // smallest clearance so far of all.
            let mut own = f64::INFINITY;
            for &k in world.obstacles.near(qi) {
                let obstacle = &obstacles[k as usize];
                // A disc whose centre is farther than R plus the smallest clearance so far (with room
                // for rounding) cannot lower it: its root is not taken.
                if let Some((centre, radius)) = obstacle.shape.round() {
                    let reach = if rigid { own } else { own.min(min_clearance) } + radius;
                    if reach > 0.0 && (qi - centre).norm_squared() > reach * reach * (1.0 + 1e-9) {
                        continue;
                    }
                }
                own = own.min(obstacle.clearance(qi));
            }
            min_clearance = min_clearance.min(own);
            if rigid {
                agent.seen = own;
                agent.seen_from[..D].copy_from_slice(&qi.0);
            }
        }
        let n = q.len();
        let known = self.graph.is(neighbours, n);
        let components = &mut self.components;
        if !known {
            components.reset(n);
        }
        let mut min_separation = f64::INFINITY;
        let (mut deviation, mut edges) = (0.0, 0usize);
        let (mut cosines, mut moving_pairs, mut close) = (0.0, 0usize, 0usize);
        let speeds = &mut self.speeds;
        speeds.clear();
        speeds.extend(p.iter().map(|pi| pi.norm()));
        // Each pair once, from its lower index (the deviation is summed with d = 0 when there is no
        // lattice, and not reported).
        let d = lattice_spacing.unwrap_or(0.0);
        for (i, &qi) in q.iter().enumerate() {
            let (pi, vi) = (p[i], speeds[i]);
            for &j in neighbours.of(i) {
                let j = j as usize;
                if j <= i {
                    continue;
                }
                edges += 1;
                if !known {
                    components.union(i, j);
                }
                let s = (q[j] - qi).norm();
                min_separation = min_separation.min(s);
                deviation += (s - d) * (s - d);
                close += (s < separation) as usize;
                let both = vi * speeds[j];
                if both > 0.0 {
                    cosines += pi.dot(p[j]) / both;
                    moving_pairs += 1;
                }
            }
        }
        let all_pairs = (n * n.saturating_sub(1) / 2).max(1);
        if !known {
            let count = components.count;
            let lambda = algebraic_connectivity(neighbours, n, count).unwrap_or(f64::NAN);
            self.graph.remember(neighbours, n, count, lambda);
        }
        let (count, connectivity) = (self.graph.components, self.graph.connectivity);
        let s = &mut self.series;
        s.t.push(t);
        s.min_clearance.push(min_clearance);
        s.min_separation.push(min_separation);
        s.components.push(count as u32);
        s.deviation_energy.push(if lattice_spacing.is_some() {
            deviation / (edges as f64 + 1.0)
        } else {
            f64::NAN
        });
        s.arrived.push(
            self.agents
                .iter()
                .filter(|a| !a.arrival_time.is_nan())
                .count() as u32,
        );
        s.order.push(if moving_pairs > 0 {
            cosines / moving_pairs as f64
        } else {
            f64::NAN
        });
        s.close_pairs.push(close as f64 / all_pairs as f64);
        s.connectivity.push(connectivity);
        let so_far = self.collision_count();
        self.series.collisions.push(so_far);
        if let Some(navigation) = navigation {
            self.series.navigation_error.push(navigation.mean_error());
        }
    }
}

/// The largest magnitude of a coordinate of `v`.
fn largest<const D: usize>(v: Vector<D>) -> f64 {
    v.0.iter().fold(0.0, |m, c| m.max(c.abs()))
}

/// Whether two lists of obstacles are the same: at once when they are one slice.
fn same(a: &[u32], b: &[u32]) -> bool {
    std::ptr::eq(a, b) || a == b
}

/// The smallest squared distance (m²) from the origin of the segment from `a` to `b` (m).
fn segment_distance_squared<const D: usize>(a: Vector<D>, b: Vector<D>) -> f64 {
    let d = b - a;
    let length2 = d.norm_squared();
    let t = if length2 > 0.0 {
        (-a.dot(d) / length2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (a + d * t).norm_squared()
}

/// How far (m) apart [`swept_touch`] looks obstacles up along a way, and the longest piece it searches.
fn sweep_spacing(touch: f64) -> f64 {
    touch.max(0.1)
}

/// How much (m) more than `touch` a bound on the clearance along a step must leave for its search to be
/// skipped: far above the rounding of positions and distances (1e-13 m at 10 km).
const SKIP_MARGIN: f64 = 1e-9;

/// The obstacle (index) and clearance (m) of the closest approach below `touch` (m) on an AUV's motion
/// over a step of dt (s) from `from` to `to` (m), each obstacle's own motion over the step taken off; None
/// if it keeps `touch` from every obstacle. The obstacles are those that may act near any point of the
/// way (looked up every `touch` along it), and each is searched along pieces no longer than that.
fn swept_touch<const D: usize>(
    world: &World<D>,
    obstacles: &[Obstacle<D>],
    from: Vector<D>,
    to: Vector<D>,
    dt: f64,
    touch: f64,
) -> Option<(u32, f64)> {
    if obstacles.is_empty() || from == to {
        return None;
    }
    let way = to - from;
    let length = way.norm();
    let spacing = sweep_spacing(touch);
    let pieces = (length / spacing).ceil().clamp(1.0, 1e4) as usize;
    let mut seen: Vec<u32> = Vec::new();
    for k in 0..=pieces {
        let at = from + way * (k as f64 / pieces as f64);
        for &o in world.obstacles.near(at) {
            if let Err(slot) = seen.binary_search(&o) {
                seen.insert(slot, o);
            }
        }
    }
    let mut best: Option<(u32, f64)> = None;
    for &k in &seen {
        let o = &obstacles[k as usize];
        // Relative to the obstacle: its motion over the step taken off the start.
        let start = from - o.velocity * dt;
        let path = to - start;
        let steps = (path.norm() / spacing).ceil().clamp(1.0, 1e4) as usize;
        for piece in 0..steps {
            let a = start + path * (piece as f64 / steps as f64);
            let part = path * (1.0 / steps as f64);
            let c = o.clearance(a + part * o.shape.closest_on_path(a, part));
            if c < touch && best.map_or(true, |(_, b)| c < b) {
                best = Some((k, c));
            }
        }
    }
    best
}

/// Disjoint sets with path halving and union by size, reused from frame to frame.
#[derive(Clone, Debug, Default)]
struct UnionFind {
    parent: Vec<usize>,
    size: Vec<usize>,
    count: usize,
}

impl UnionFind {
    fn reset(&mut self, n: usize) {
        self.parent.clear();
        self.parent.extend(0..n);
        self.size.clear();
        self.size.resize(n, 1);
        self.count = n;
    }

    fn find(&mut self, mut x: usize) -> usize {
        while self.parent[x] != x {
            self.parent[x] = self.parent[self.parent[x]];
            x = self.parent[x];
        }
        x
    }

    fn union(&mut self, a: usize, b: usize) {
        let (mut a, mut b) = (self.find(a), self.find(b));
        if a == b {
            return;
        }
        if self.size[a] < self.size[b] {
            std::mem::swap(&mut a, &mut b);
        }
        self.parent[b] = a;
        self.size[a] += self.size[b];
        self.count -= 1;
    }
}

/// The measures of a run so far, as reported: each AUV's (`agents`, one value per AUV each), the
/// collisions (at most [`RECORDED_COLLISIONS`] with who, when, where), the closest pair, and the
/// `series` (one value per recorded frame each).
#[derive(Clone, Debug, Serialize)]
pub struct Report {
    pub agents: AgentsReport,
    pub pair_collisions: u64,
    pub collisions: Vec<CollisionReport>,
    pub min_separation: f64,
    pub min_separation_time: f64,
    pub min_separation_pair: (i64, i64),
    pub series: Series,
}

/// One value per AUV of each of its measures (see [`AgentRecord`]).
#[derive(Clone, Debug, Serialize)]
pub struct AgentsReport {
    pub min_clearance: Vec<f64>,
    pub min_clearance_time: Vec<f64>,
    pub min_clearance_obstacle: Vec<i64>,
    pub arrival_time: Vec<f64>,
    pub in_at_end: Vec<bool>,
    pub path_length: Vec<f64>,
    pub control_effort: Vec<f64>,
    pub obstacle_collisions: Vec<u64>,
    pub filter_adjusted: Vec<u64>,
    pub filter_neighbours_relaxed: Vec<u64>,
    pub filter_all_relaxed: Vec<u64>,
}

/// One collision as reported: two AUVs (`auvs`) or an AUV and an obstacle, when it started (`t`, s),
/// where (`position`, m) and how close (`distance`, m: between the centres, or the clearance).
#[derive(Clone, Debug, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum CollisionReport {
    Auvs {
        auvs: (u32, u32),
        t: f64,
        position: Vec<f64>,
        distance: f64,
    },
    Obstacle {
        auv: u32,
        obstacle: u32,
        t: f64,
        position: Vec<f64>,
        distance: f64,
    },
}

impl Metrics {
    /// The measures so far, as reported (see [`Report`]), with empty `series`: a caller reads
    /// [`Metrics::series`] in place ([`crate::Simulation::report`] copies them in).
    pub fn report_without_series(&self) -> Report {
        Report {
            agents: AgentsReport {
                min_clearance: self.per_agent(|a| a.min_clearance),
                min_clearance_time: self.per_agent(|a| a.min_clearance_time),
                min_clearance_obstacle: self.per_agent(|a| a.min_clearance_obstacle),
                arrival_time: self.per_agent(|a| a.arrival_time),
                in_at_end: self.per_agent(|a| a.inside),
                path_length: self.per_agent(|a| a.path_length),
                control_effort: self.per_agent(|a| a.control_effort),
                obstacle_collisions: self.per_agent(|a| a.obstacle_collisions),
                filter_adjusted: self.per_agent(|a| a.filter_adjusted),
                filter_neighbours_relaxed: self.per_agent(|a| a.filter_neighbours_relaxed),
                filter_all_relaxed: self.per_agent(|a| a.filter_all_relaxed),
            },
            pair_collisions: self.pair_collisions,
            collisions: self
                .collisions
                .iter()
                .map(|c| {
                    let (t, position, distance) = (c.t, c.position.clone(), c.distance);
                    match c.who {
                        Collided::Agents(i, j) => CollisionReport::Auvs {
                            auvs: (i, j),
                            t,
                            position,
                            distance,
                        },
                        Collided::Obstacle { agent, obstacle } => CollisionReport::Obstacle {
                            auv: agent,
                            obstacle,
                            t,
                            position,
                            distance,
                        },
                    }
                })
                .collect(),
            min_separation: self.min_separation,
            min_separation_time: self.min_separation_time,
            min_separation_pair: self.min_separation_pair,
            series: Series::default(),
        }
    }
}
