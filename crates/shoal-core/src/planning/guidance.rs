//! Guidance as a layer of the step, with memory: the plans in force, each AUV's goal, when to plan
//! again. Before each step's controls every AUV's goal is read from its plan's field at its position (in
//! parallel, each AUV its own slot, so any thread count gives the same bits); where the field says
//! nothing (a blocked cell, outside the region) the AUV keeps its last goal, and once near its own goal
//! it pulls straight at it. With moving obstacles the fields are computed anew every `replan_every`
//! seconds of simulated time, at fixed steps, so a run stays the same whatever the machine.
//!
//! **Goals of their own.** AUVs with a shared target have one plan. AUVs with goals of their own are
//! planned for by goal region: goals are gathered, in order, into balls that keep the clearance from
//! every obstacle (the first goal of a region is its centre), and one field leads to each region; within
//! its region, or within the safe radius of its own goal, an AUV pulls straight at its own goal.
//!
//! **One way for neighbours.** Where two ways of equal length part (the ridge of the field behind an
//! obstacle that can be passed on either side), neighbours on either side of the ridge would be pulled
//! apart while the formation holds them together: a new equilibrium. So an AUV whose descent parts from
//! a neighbour's (of its region) by more than a right angle takes the goal of the one of them whose way
//! is shortest (the lower index on a tie), if the straight line to it crosses only free cells: the group
//! goes round on one side. The comparison is made only in the plan's parting zone
//! ([`Plan::parting_zone`]), near the ridges, so elsewhere an AUV's goal costs one lookup.
//!
//! **Room for those still coming.** With goals of their own, an AUV that has arrived steps aside, by one
//! lattice spacing across the other's way, while it is in the way of a neighbour that has not arrived
//! and is slower than [`YIELD_SPEED`]: ahead of it and nearer than [`IN_THE_WAY`] to the straight
//! segment from it to its goal (not to the line on beyond its goal). It goes back to its goal once it is
//! in no one's way; until it is back in its goal's safe area it still makes room, so it holds about
//! [`IN_THE_WAY`] off the other's line rather than swinging back into it.

use super::flyable::Flyability;
use super::grid::FREE;
use super::plan::{region, NoWay, Plan};
use super::spec::{GuidanceSpec, MAX_CELLS};
use crate::error::{Error, Result};
use crate::neighbors::Neighbours;
use crate::obstacles::Obstacle;
use crate::parallel;
use crate::vector::Vector;
use std::sync::Arc;

/// Below this speed (m/s) a neighbour that has not arrived and heads at an AUV that has is waiting for
/// it to make room.
pub const YIELD_SPEED: f64 = 0.5;

/// How near (m) to a waiting neighbour's straight line to its goal an AUV that has arrived is in its way
/// (and the least distance it steps aside): wider than two hulls and the filter's margin, so that where
/// it holds, at this distance off the line, the other passes. A cone of directions instead (within 45° of
/// the way, as before) held AUVs pressed against its edge: the one that arrived stepped back into the way
/// as soon as the other, sliding round it, took it out of the cone.
pub const IN_THE_WAY: f64 = 5.0;

/// What an AUV last read from its plan: its cell, the cell's steering, the cell's T (m).
#[derive(Clone, Copy, Debug)]
struct Seen<const D: usize> {
    cell: usize,
    steer: [f32; D],
    cost: f64,
    /// Whether the cell is in the plan's parting zone (see [`Plan::parting_zone`]).
    parting: bool,
}

impl<const D: usize> Seen<D> {
    const NONE: Self = Seen {
        cell: usize::MAX,
        steer: [f32::NAN; D],
        cost: f64::INFINITY,
        parting: false,
    };

    /// Whether the steering is a way (not "the target", not "nothing").
    fn steers(&self) -> bool {
        self.steer[0].is_finite()
    }
}

/// One goal region and the plan that leads to it.
#[derive(Clone, Debug)]
struct Region<const D: usize> {
    plan: Arc<Plan<D>>,
    /// The plan's parting zone for the interaction range: only there are neighbours' ways compared.
    zone: Arc<Vec<bool>>,
    /// The region's centre (m) and the distance (m) of its farthest goal from it: within that, every
    /// straight line to a goal of the region keeps the clearance.
    centre: Vector<D>,
    spread: f64,
}

/// How the guidance plans: its specification, the obstacles at the start, the law it keeps its ways
/// flyable for, and the swarm's interaction range (m), whether obstacles move, the time step (s).
pub struct Setting<'a, const D: usize> {
    pub spec: &'a GuidanceSpec,
    pub obstacles: &'a [Obstacle<D>],
    pub law: Option<Flyability<'a, D>>,
    pub safe_radius: f64,
    pub range: f64,
    pub moving: bool,
    pub dt: f64,
}

#[derive(Clone, Debug)]
pub struct Guidance<const D: usize> {
    regions: Vec<Region<D>>,
    /// Per AUV: its region and its own goal (m).
    member: Vec<u32>,
    homes: Vec<Vector<D>>,
    /// Per distinct goal position, in the order given: its region.
    goal_region: Vec<u32>,
    /// The distinct goal positions (m), in the order first given: what `goal_region` is indexed by.
    distinct: Vec<Vector<D>>,
    safe_radius: f64,
    goals: Vec<Vector<D>>,
    /// Per AUV, the cell it was in at the last step, that cell's steering and T (m): an AUV stays in a
    /// cell for several steps, and reading its own slot spares a read far into the plan's arrays.
    seen: Vec<Seen<D>>,
    /// Per AUV, the goal its own cell gives (before it may follow a neighbour's way).
    own: Vec<Vector<D>>,
    /// Per AUV with a goal of its own, whether it has come to its goal's region (or its goal's safe
    /// area) since the first plan, where the law steers it without the formation term from then on.
    settling: Vec<bool>,
    /// Per AUV, whether it was stalled where AUVs that have arrived hold it (outside its goal's full
    /// safe area, or among AUVs settled at goals of their own) and is let in (see
    /// [`Guidance::let_in`]): the law steers it without the formation term from then on.
    let_in: Vec<bool>,
    /// Once an AUV has been let in: per AUV, whether it has been within its goal's safe area since.
    been_in: Option<Vec<bool>>,
    /// Per AUV, whether it has stepped aside to make room and not been back in its goal's safe area
    /// since (see [`make_room`]).
    aside: Vec<bool>,
    range: f64,
    /// Steps between plans; 0: never again (no obstacle moves).
    replan_steps: u64,
    /// Plans made after the first (of every region).
    pub replans: u64,
    /// The starts (m) the first plans were made for.
    pub starts: Vec<Vector<D>>,
    /// Wall-clock time of the first plans and the way (s).
    pub first_planning_time: f64,
    /// The way from the start of the AUV nearest the swarm's centre (m), from the first plan; empty if
    /// it has none.
    pub path: Vec<Vector<D>>,
    /// Per start, whether the first plan gives it a way (and why not).
    pub reach: Vec<std::result::Result<(), NoWay>>,
}

/// Gathers `goals` (m), in order, into regions: (centre, spread) per region and each goal's region. A goal
/// joins the first region whose ball grown to hold it keeps `clearance` (m) from every obstacle.
fn goal_regions<const D: usize>(
    goals: &[Vector<D>],
    obstacles: &[Obstacle<D>],
    clearance: f64,
) -> (Vec<(Vector<D>, f64)>, Vec<u32>) {
    let room = |c: Vector<D>| {
        obstacles
            .iter()
            .map(|o| o.clearance(c))
            .fold(f64::INFINITY, f64::min)
            - clearance
    };
    let mut regions: Vec<(Vector<D>, f64, f64)> = Vec::new();
    let mut of = Vec::with_capacity(goals.len());
    for &g in goals {
        let joined = regions.iter_mut().position(|(c, spread, free)| {
            let r = spread.max((g - *c).norm());
            let fits = r <= *free;
            if fits {
                *spread = r;
            }
            fits
        });
        let k = joined.unwrap_or_else(|| {
            regions.push((g, 0.0, room(g)));
            regions.len() - 1
        });
        of.push(k as u32);
    }
    (regions.into_iter().map(|(c, s, _)| (c, s)).collect(), of)
}

impl<const D: usize> Guidance<D> {
    /// Plans for AUVs at `q` (m) whose own goals are `homes` (m, one per AUV: the target for all, or
    /// each its own). An error names `guidance.resolution` when the regions' grids together would
    /// hold more than [`MAX_CELLS`] cells.
    pub fn new(setting: &Setting<'_, D>, q: &[Vector<D>], homes: &[Vector<D>]) -> Result<Self> {
        let clock = std::time::Instant::now();
        let spec = setting.spec;
        let mut distinct: Vec<Vector<D>> = Vec::new();
        let mut goal_of = Vec::with_capacity(homes.len());
        for &h in homes {
            let k = distinct.iter().position(|&g| g == h).unwrap_or_else(|| {
                distinct.push(h);
                distinct.len() - 1
            });
            goal_of.push(k);
        }
        let (balls, goal_region) = goal_regions(&distinct, setting.obstacles, spec.clearance);
        let mut points = q.to_vec();
        points.extend_from_slice(&distinct);
        let (c0, r0) = (balls[0].0, balls[0].1.max(setting.safe_radius));
        let bounds = region(spec, setting.obstacles, &points, c0, r0);
        let cells = crate::planning::grid::Grid::size_over(bounds.0, bounds.1, spec.resolution)?
            .iter()
            .product::<usize>();
        if cells.saturating_mul(balls.len()) > MAX_CELLS {
            return Err(Error::invalid(
                "guidance.resolution",
                spec.resolution,
                format!(
                    "the AUVs' goals fall into {} regions of {} cells' plans each, more than {} cells in \
                     all: use larger cells, or goals closer together",
                    balls.len(),
                    cells,
                    MAX_CELLS
                ),
            ));
        }
        let law = setting.law.as_ref();
        let regions = balls
            .iter()
            .map(|&(centre, spread)| {
                let plan = Plan::new(
                    spec,
                    bounds,
                    setting.obstacles,
                    centre,
                    spread.max(setting.safe_radius),
                    law,
                )?;
                Ok(Region {
                    zone: Arc::new(plan.parting_zone(setting.range)),
                    plan: Arc::new(plan),
                    centre,
                    spread,
                })
            })
            .collect::<Result<Vec<_>>>()?;
        let member: Vec<u32> = goal_of.iter().map(|&k| goal_region[k]).collect();
        let mut guidance = Guidance {
            starts: q.to_vec(),
            first_planning_time: 0.0,
            path: Vec::new(),
            reach: Vec::new(),
            goals: homes.to_vec(),
            seen: vec![Seen::NONE; q.len()],
            own: homes.to_vec(),
            settling: vec![false; homes.len()],
            let_in: vec![false; homes.len()],
            been_in: None,
            aside: vec![false; homes.len()],
            homes: homes.to_vec(),
            member,
            goal_region,
            distinct,
            safe_radius: setting.safe_radius,
            regions,
            range: setting.range,
            replan_steps: if setting.moving {
                ((spec.replan_every / setting.dt).round() as u64).max(1)
            } else {
                0
            },
            replans: 0,
        };
        guidance.settle_starts(q, setting.obstacles, law);
        guidance.first_planning_time = clock.elapsed().as_secs_f64();
        Ok(guidance)
    }

    /// What the first plans say of the starts: each one's way, the drawn way, the first goals.
    fn settle_starts(
        &mut self,
        q: &[Vector<D>],
        obstacles: &[Obstacle<D>],
        law: Option<&Flyability<D>>,
    ) {
        self.reach = q
            .iter()
            .enumerate()
            .map(|(i, &qi)| self.plan_of(i).reach(qi, law.map(|l| (l, obstacles))))
            .collect();
        self.path = centre_start(q)
            .and_then(|(i, qi)| self.plan_of(i).path(qi))
            .unwrap_or_default();
        self.seen.fill(Seen::NONE);
        self.update_goals(q, None, None);
    }

    /// Gives the AUVs the goals `homes` (m) instead, each one of the goals planned for (a reassignment
    /// of them, as [`Guidance::way_length`] measures them), and settles the starts again.
    pub fn reassign(
        &mut self,
        homes: &[Vector<D>],
        obstacles: &[Obstacle<D>],
        law: Option<&Flyability<D>>,
    ) {
        for (i, h) in homes.iter().enumerate() {
            let k = self.distinct.iter().position(|g| g == h).unwrap_or(0);
            self.member[i] = self.goal_region[k];
        }
        self.homes = homes.to_vec();
        self.goals = homes.to_vec();
        self.own = homes.to_vec();
        self.settling.fill(false);
        let starts = self.starts.clone();
        self.settle_starts(&starts, obstacles, law);
    }

    /// The length (m) of the way from `q` (m) to the goal `goal` (m, one planned for): the straight line
    /// plus the detour the field measures to the goal's region (its T less the straight distance to
    /// the region's centre); ∞ where the field has no way.
    pub fn way_length(&self, q: Vector<D>, goal: Vector<D>) -> f64 {
        let Some(k) = self.distinct.iter().position(|&g| g == goal) else {
            return f64::INFINITY;
        };
        let region = &self.regions[self.goal_region[k] as usize];
        let t = region
            .plan
            .grid
            .locate(q)
            .map_or(f64::INFINITY, |c| region.plan.cost[c]);
        (q - goal).norm() + (t - (q - region.centre).norm()).max(0.0)
    }

    /// The plan that leads AUV i.
    pub fn plan_of(&self, i: usize) -> &Plan<D> {
        &self.regions[self.member[i] as usize].plan
    }

    /// The first region's plan (the only one with a shared target).
    pub fn plan(&self) -> &Plan<D> {
        &self.regions[0].plan
    }

    /// How many goal regions (plans) there are.
    pub fn region_count(&self) -> usize {
        self.regions.len()
    }

    /// Each AUV's goal for the next controls (m).
    pub fn goals(&self) -> &[Vector<D>] {
        &self.goals
    }

    /// Per AUV, whether it has a goal of its own and has come to its region (or its safe area) since the
    /// first plan: there the goals say where each AUV stays, and the formation, which would hold the
    /// swarm in whatever order it came, gives way to them.
    pub fn settling(&self) -> &[bool] {
        &self.settling
    }

    /// Per AUV, whether it has arrived at its own goal and stepped aside to make room, and not been back
    /// in its goal's safe area since.
    pub fn making_room(&self) -> &[bool] {
        &self.aside
    }

    /// Lets `auvs` in where they are held outside their goal's safe area by the AUVs that have arrived
    /// there (the formation's lattice, packed unevenly against the area's rim, holds them out with a
    /// repulsion far above the attraction): from now on the law steers them without the formation term,
    /// as it steers AUVs settling at goals of their own, so they press in toward the goal, the safety
    /// filter keeps them apart from the others, and the AUVs that have arrived, whose formation term
    /// still repels them from a newcomer nearer than the spacing, give way.
    /// An AUV that had arrived and is pushed out again by one let in is let in at once, so that making
    /// room does not wait a stall's window for every AUV it moves. `q` (m): where the AUVs are.
    pub fn let_in(&mut self, auvs: &[usize], q: &[Vector<D>]) {
        for &i in auvs {
            self.let_in[i] = true;
            self.settling[i] = true;
        }
        if self.been_in.is_none() {
            self.been_in = Some(self.inside(q).collect());
        }
    }

    /// Per AUV, whether it is within its goal's safe area.
    fn inside<'a>(&'a self, q: &'a [Vector<D>]) -> impl Iterator<Item = bool> + 'a {
        within(q, &self.homes, self.safe_radius)
    }

    /// Once AUVs are let in, lets in those pushed out of their goal's safe area after they had arrived.
    fn let_in_pushed_out(&mut self, q: &[Vector<D>]) {
        let Some(been_in) = self.been_in.as_mut() else {
            return;
        };
        for (i, inside) in within(q, &self.homes, self.safe_radius).enumerate() {
            if inside {
                been_in[i] = true;
            } else if been_in[i] {
                self.let_in[i] = true;
                self.settling[i] = true;
            }
        }
    }

    /// How far (m) AUV i at `q` still has to go along its way: T at its cell plus the straight distance
    /// from its region's centre to its own goal, or the straight distance within its region or near its
    /// goal; None where its plan says nothing.
    pub fn remaining(&self, i: usize, q: Vector<D>) -> Option<f64> {
        let region = &self.regions[self.member[i] as usize];
        let home = self.homes[i];
        if (q - home).norm() <= self.safe_radius || (q - region.centre).norm() <= region.spread {
            return Some((q - home).norm());
        }
        let t = region.plan.cost[region.plan.grid.locate(q)?];
        t.is_finite().then(|| t + (region.centre - home).norm())
    }

    /// At step `step`: plans again if it is time (the obstacles where they are now), then reads each
    /// AUV's goal at `q` (m), with `neighbours` (lists for this `q`) to keep neighbours on one way and
    /// the AUVs' velocities `p` (m/s) to make room for those still coming.
    pub fn update(
        &mut self,
        step: u64,
        (q, p): (&[Vector<D>], &[Vector<D>]),
        obstacles: &[Obstacle<D>],
        neighbours: &Neighbours,
    ) {
        if self.replan_steps > 0 && step > 0 && step % self.replan_steps == 0 {
            for region in &mut self.regions {
                region.plan = Arc::new(region.plan.replanned(obstacles));
                region.zone = Arc::new(region.plan.parting_zone(self.range));
                self.replans += 1;
            }
            self.seen.fill(Seen::NONE);
        }
        self.let_in_pushed_out(q);
        self.update_goals(q, Some(neighbours), Some(p));
    }

    /// Plans region r again among `obstacles` with `plan` in place of its own (a passage closed), and
    /// returns the plan it had.
    pub fn replace_plan(&mut self, r: usize, plan: Plan<D>) -> Arc<Plan<D>> {
        let region = &mut self.regions[r];
        let old = std::mem::replace(&mut region.plan, Arc::new(plan));
        region.zone = Arc::new(region.plan.parting_zone(self.range));
        self.seen.fill(Seen::NONE);
        old
    }

    /// AUV i's region.
    pub fn region_of(&self, i: usize) -> usize {
        self.member[i] as usize
    }

    fn update_goals(
        &mut self,
        q: &[Vector<D>],
        neighbours: Option<&Neighbours>,
        p: Option<&[Vector<D>]>,
    ) {
        let (regions, member, homes) = (&self.regions, &self.member, &self.homes);
        let near_home = self.safe_radius * self.safe_radius;
        // Each AUV's own goal; where the field says nothing, its last goal.
        let (own, seen, goals) = (&mut self.own, &mut self.seen, &self.goals);
        parallel::for_each_pair_mut(own, seen, 256, |i, own, seen| {
            *own = goals[i];
            let region = &regions[member[i] as usize];
            let (plan, home) = (&*region.plan, homes[i]);
            if (q[i] - home).norm_squared() <= near_home
                || (q[i] - region.centre).norm() <= region.spread
            {
                *own = home;
                return;
            }
            let Some(cell) = plan.grid.locate(q[i]) else {
                return;
            };
            if seen.cell != cell {
                *seen = Seen {
                    cell,
                    steer: plan.steer[cell],
                    cost: plan.cost[cell],
                    parting: region.zone[cell],
                };
            }
            if let Some(g) = plan.goal_by(q[i], seen.steer) {
                *own = if g == plan.target { home } else { g };
            }
        });
        let shared = self.regions.len() == 1 && self.homes.iter().all(|&h| h == self.homes[0]);
        if !shared {
            let let_in = &self.let_in;
            parallel::for_each_mut(&mut self.settling, 256, |i, settling| {
                let region = &regions[member[i] as usize];
                // Once settled, for good: an AUV pushed off its goal (making room, or by one passing)
                // would otherwise take the formation term again and be dragged off by the passer.
                *settling = *settling
                    || let_in[i]
                    || (q[i] - homes[i]).norm_squared() <= near_home
                    || (q[i] - region.centre).norm() <= region.spread;
            });
        }
        let (own, seen) = (&self.own, &self.seen);
        parallel::for_each_pair_mut(&mut self.goals, &mut self.aside, 256, |i, goal, aside| {
            *goal = own[i];
            let Some(neighbours) = neighbours else {
                return;
            };
            if !shared {
                if let Some(p) = p {
                    let room = make_room(i, q, p, homes, near_home, *aside, neighbours);
                    *aside =
                        room.is_some() || (*aside && (q[i] - homes[i]).norm_squared() > near_home);
                    if let Some(room) = room {
                        *goal = room;
                        return;
                    }
                }
            }
            if !(seen[i].parting && seen[i].steers()) {
                return;
            }
            let (a, mut best) = (seen[i].steer, (seen[i].cost, i));
            for &j in neighbours.of(i) {
                let j = j as usize;
                let b = &seen[j];
                if member[j] != member[i] {
                    continue;
                }
                let parting = (0..D).map(|k| a[k] * b.steer[k]).sum::<f32>() < 0.0;
                if parting && b.steers() && (b.cost, j) < best {
                    best = (b.cost, j);
                }
            }
            let j = best.1;
            let plan = &regions[member[i] as usize].plan;
            if j != i && plan.grid.segment_clear(q[i], q[j], FREE) {
                *goal = own[j];
            }
        });
    }
}

/// Where AUV i, arrived at its own goal (or `aside`, making room since), steps to make room (m): one
/// lattice spacing (the neighbour's distance, at least [`IN_THE_WAY`]) across the way of the nearest
/// neighbour that has not arrived, is slower than [`YIELD_SPEED`] and whose way it is in (ahead of it,
/// nearer than [`IN_THE_WAY`] to the straight segment from it to its goal); None if it is in no waiting
/// one's way.
fn make_room<const D: usize>(
    i: usize,
    q: &[Vector<D>],
    p: &[Vector<D>],
    homes: &[Vector<D>],
    near_home: f64,
    aside: bool,
    neighbours: &Neighbours,
) -> Option<Vector<D>> {
    if !aside && (q[i] - homes[i]).norm_squared() > near_home {
        return None;
    }
    let waiting = neighbours
        .of(i)
        .iter()
        .map(|&j| j as usize)
        .filter(|&j| {
            let to_goal = homes[j] - q[j];
            let to_me = q[i] - q[j];
            let length = to_goal.norm();
            if length * length <= near_home || p[j].norm() >= YIELD_SPEED {
                return false;
            }
            // Nearer than IN_THE_WAY to its way: the segment to its goal, not the line on beyond it
            // (beyond the goal, on the line, the one waiting held another there for good: seed 12011).
            let ahead = to_goal.dot(to_me) / length;
            let off = if ahead < length {
                to_me.norm_squared() - ahead * ahead
            } else {
                (q[i] - homes[j]).norm_squared()
            };
            ahead > 0.0 && off < IN_THE_WAY * IN_THE_WAY
        })
        .min_by(|&a, &b| (q[a] - q[i]).norm().total_cmp(&(q[b] - q[i]).norm()))?;
    let way = homes[waiting] - q[waiting];
    let along = way * (1.0 / way.norm());
    let off = (q[i] - q[waiting]) - along * (q[i] - q[waiting]).dot(along);
    let side = if off.norm() > 1e-9 {
        off * (1.0 / off.norm())
    } else {
        // Straight ahead of it: step to its left (about z in 3-D), or along y.
        let mut s = Vector::ZERO;
        s.0[0] = -along.0[1];
        s.0[1] = along.0[0];
        if s.norm() > 1e-9 {
            s * (1.0 / s.norm())
        } else {
            let mut y = Vector::ZERO;
            y.0[1] = 1.0;
            y
        }
    };
    Some(homes[i] + side * (q[i] - q[waiting]).norm().max(IN_THE_WAY))
}

/// The start nearest the swarm's centre (the first such on a tie) and its index, None for no AUV.
pub fn centre_start<const D: usize>(q: &[Vector<D>]) -> Option<(usize, Vector<D>)> {
    let mean = q.iter().fold(Vector::ZERO, |a, &b| a + b) * (1.0 / q.len().max(1) as f64);
    q.iter()
        .copied()
        .enumerate()
        .min_by(|a, b| (a.1 - mean).norm().total_cmp(&(b.1 - mean).norm()))
}

/// Per AUV, whether it is within `radius` (m) of its home.
fn within<'a, const D: usize>(
    q: &'a [Vector<D>],
    homes: &'a [Vector<D>],
    radius: f64,
) -> impl Iterator<Item = bool> + 'a {
    q.iter()
        .zip(homes)
        .map(move |(&qi, &h)| (qi - h).norm_squared() <= radius * radius)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// AUV 0 has arrived at its goal; AUV 1 waits (at rest) 1.8 m from it with its goal 100 m on, AUV 0
    /// `angle` off its way.
    fn pressed(angle: f64) -> (Vec<Vector<2>>, Vec<Vector<2>>, Vec<Vector<2>>) {
        let q1 = Vector([0.0, 0.0]);
        let q0 = Vector([1.8 * angle.sin(), 1.8 * angle.cos()]);
        (
            vec![q0, q1],
            vec![Vector::ZERO; 2],
            vec![q0, Vector([0.0, 100.0])],
        )
    }

    /// Pressed against it just outside 45° of its way (where the cone of directions, as before, held
    /// both: seeds 7000 and 9503 of the users' worlds), the one that arrived steps aside, across the
    /// other's way, to at least [`IN_THE_WAY`] off its line; one 6 m off the line is in no one's way.
    #[test]
    fn an_arrived_auv_steps_aside_for_a_waiting_one_whose_way_it_is_in() {
        for angle in [0.0f64, 30.0, 46.0, 60.0] {
            let (q, p, homes) = pressed(angle.to_radians());
            let lists = Neighbours::brute_force(&q, 8.4);
            let aside = make_room(0, &q, &p, &homes, 9.0, false, &lists)
                .unwrap_or_else(|| panic!("no room made at {angle}°"));
            assert!(
                aside.0[0].abs() >= IN_THE_WAY,
                "at {angle}°: steps to {aside:?}"
            );
            // The one waiting makes no room: it has not arrived.
            assert_eq!(make_room(1, &q, &p, &homes, 9.0, false, &lists), None);
        }
        let (mut q, p, mut homes) = pressed(0.0);
        (q[0], homes[0]) = (Vector([6.0, 3.0]), Vector([6.0, 3.0]));
        let lists = Neighbours::brute_force(&q, 8.4);
        assert_eq!(make_room(0, &q, &p, &homes, 9.0, false, &lists), None);
        // Behind it, or beside a neighbour that moves on, it stays.
        let (mut q, mut p, mut homes) = pressed(0.0);
        (q[0], homes[0]) = (Vector([0.0, -1.8]), Vector([0.0, -1.8]));
        let lists = Neighbours::brute_force(&q, 8.4);
        assert_eq!(make_room(0, &q, &p, &homes, 9.0, false, &lists), None);
        let (q, _, homes) = pressed(0.0);
        p[1] = Vector([0.0, 1.0]);
        let lists = Neighbours::brute_force(&q, 8.4);
        assert_eq!(make_room(0, &q, &p, &homes, 9.0, false, &lists), None);
    }

    /// On the waiting one's line but beyond its goal (by more than [`IN_THE_WAY`]), an AUV that has
    /// arrived is in no one's way: the one waiting stops at its goal short of it. (Taking the line on
    /// beyond the goal, four AUVs of users' world seed 12011, each a few metres beyond another's goal,
    /// made room for each other to the end of the run, 3.3–5.1 m out of their own safe areas.)
    #[test]
    fn an_auv_beyond_the_waiting_ones_goal_is_not_in_its_way() {
        let (mut q, p, mut homes) = pressed(0.0);
        homes[1] = Vector([0.0, 4.0]);
        for (y, in_the_way) in [(3.0, true), (8.0, true), (9.5, false), (12.0, false)] {
            (q[0], homes[0]) = (Vector([1.0, y]), Vector([1.0, y]));
            let lists = Neighbours::brute_force(&q, 20.0);
            let room = make_room(0, &q, &p, &homes, 9.0, false, &lists);
            assert_eq!(room.is_some(), in_the_way, "at {y} m along its way");
        }
    }

    /// Stepped aside out of its goal's safe area, it goes on making room (instead of swinging back
    /// into the way as soon as it is out of it): only an AUV that has arrived, or is making room, does.
    #[test]
    fn an_auv_making_room_goes_on_until_it_is_in_no_ones_way() {
        let (mut q, p, homes) = pressed(0.0);
        q[0] = homes[0] + Vector([4.0, 0.0]);
        let lists = Neighbours::brute_force(&q, 8.4);
        assert_eq!(make_room(0, &q, &p, &homes, 9.0, false, &lists), None);
        assert!(make_room(0, &q, &p, &homes, 9.0, true, &lists).is_some());
    }
}
