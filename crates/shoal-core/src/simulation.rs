//! The step loop: evaluate every control from the read-only state, then move the vehicles; record every k-th
//! step.

use crate::acoustic::Acoustic;
use crate::control::{Scratch, Term, PARALLEL_MIN_AGENTS};
use crate::error::{Error, Result};
use crate::escape::Escape;
use crate::metrics::{Metrics, DEFAULT_PROXIMITY_RANGE};
use crate::neighbors::{Neighbours, VerletLists};
use crate::spec::World;
use crate::vector::Vector;
use rayon::prelude::*;

/// Recorded frames, flat and row-major: `q`, `p`, `u` have shape (frames, N, D), `t` and `step` (frames,);
/// `obstacles` (frames, M, D) holds every obstacle's anchor (m) when some obstacle moves, else nothing.
#[derive(Clone, Debug, Default)]
pub struct Frames {
    pub step: Vec<u64>,
    pub t: Vec<f64>,
    pub q: Vec<f64>,
    pub p: Vec<f64>,
    pub u: Vec<f64>,
    pub obstacles: Vec<f64>,
}

impl Frames {
    pub fn len(&self) -> usize {
        self.t.len()
    }

    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }

    fn push<const D: usize>(
        &mut self,
        step: u64,
        t: f64,
        q: &[Vector<D>],
        p: &[Vector<D>],
        u: &[Vector<D>],
    ) {
        self.step.push(step);
        self.t.push(t);
        for (dst, src) in [(&mut self.q, q), (&mut self.p, p), (&mut self.u, u)] {
            for v in src {
                dst.extend_from_slice(&v.0);
            }
        }
    }

    fn reserve(&mut self, frames: usize, values_per_frame: usize) {
        self.step.reserve(frames);
        self.t.reserve(frames);
        for dst in [&mut self.q, &mut self.p, &mut self.u] {
            dst.reserve(frames * values_per_frame);
        }
    }
}

/// A running simulation: the world, the swarm's state, and the scratch buffers a step reuses.
pub struct Simulation<const D: usize> {
    world: World<D>,
    q: Vec<Vector<D>>,
    p: Vec<Vector<D>>,
    u: Vec<Vector<D>>,
    /// Headings (rad) of surge-yaw vehicles; empty for the double integrator.
    heading: Vec<f64>,
    /// The current's drift velocity c(q_k) (m/s) at the start of a step; empty in still water.
    drift: Vec<Vector<D>>,
    /// Stall detection and escape, if the world has it.
    escape: Option<Escape<D>>,
    /// Acoustic links, if the world has them: the formation term then uses the states last received.
    acoustic: Option<Acoustic<D>>,
    step: u64,
    search: VerletLists<D>,
    neighbours: Neighbours,
    scratch: Scratch<D>,
    metrics: Metrics,
    lattice_spacing: Option<f64>,
}

impl<const D: usize> Simulation<D> {
    /// Starts from positions `q` (m) and velocities `p` (m/s), flat (N·D,) row-major.
    pub fn new(world: World<D>, q: &[f64], p: &[f64]) -> Result<Self> {
        if q.len() % D != 0 || q.len() != p.len() {
            return Err(Error::Shape(format!(
                "positions ({}) and velocities ({}) must both hold N×{D} values",
                q.len(),
                p.len()
            )));
        }
        let q: Vec<Vector<D>> = q.chunks_exact(D).map(Vector::from_slice).collect();
        let p: Vec<Vector<D>> = p.chunks_exact(D).map(Vector::from_slice).collect();
        let mut world = world;
        world.controller.set_time(0.0);
        world.check_state(&q, &p)?;
        let heading = world
            .vehicle
            .initial_headings(&q, &p, world.controller.target())?;
        let n = q.len();
        let escape = match &world.escape {
            Some(e) => Some(Escape::new(e, n, world.controller.target())?),
            None => None,
        };
        let acoustic = match &world.acoustic {
            Some(a) => Some(Acoustic::new(a, n, world.dt)?),
            None => None,
        };
        let lattice_spacing = world.controller.terms().iter().find_map(|t| match t {
            Term::Formation(f) => Some(f.d),
            _ => None,
        });
        let mut sim = Simulation {
            world,
            u: vec![Vector::ZERO; n],
            q,
            p,
            heading,
            drift: Vec::new(),
            escape,
            acoustic,
            step: 0,
            search: VerletLists::default(),
            neighbours: Neighbours::default(),
            scratch: Scratch::default(),
            metrics: Metrics::new(n),
            lattice_spacing,
        };
        sim.evaluate(false);
        Ok(sim)
    }

    pub fn world(&self) -> &World<D> {
        &self.world
    }

    pub fn step_count(&self) -> u64 {
        self.step
    }

    /// Current time (s): step count × dt, not an accumulated sum, so it does not drift.
    pub fn time(&self) -> f64 {
        self.step as f64 * self.world.dt
    }

    pub fn positions(&self) -> &[Vector<D>] {
        &self.q
    }

    pub fn velocities(&self) -> &[Vector<D>] {
        &self.p
    }

    /// Headings (rad, in [−π, π)) of surge-yaw vehicles; empty for the double integrator.
    pub fn headings(&self) -> &[f64] {
        &self.heading
    }

    /// Controls at the current state (m/s²): what the next step applies.
    pub fn controls(&self) -> &[Vector<D>] {
        &self.u
    }

    pub fn neighbours(&self) -> &Neighbours {
        &self.neighbours
    }

    /// How many times the neighbour candidates were searched anew (the other steps only filtered them).
    pub fn neighbour_rebuilds(&self) -> u64 {
        self.search.rebuilds()
    }

    /// Stalls detected and escapes begun per AUV, when the world detects stalls.
    pub fn escape(&self) -> Option<&Escape<D>> {
        self.escape.as_ref()
    }

    /// The acoustic links' state and message counts, when the world has them.
    pub fn acoustic(&self) -> Option<&Acoustic<D>> {
        self.acoustic.as_ref()
    }

    pub fn metrics(&self) -> &Metrics {
        &self.metrics
    }

    fn proximity_range(&self) -> f64 {
        match self.world.controller.interaction_range() {
            r if r > 0.0 => r,
            _ => DEFAULT_PROXIMITY_RANGE,
        }
    }

    /// Phase one at the current state (obstacles already where they are at this time): neighbours, every
    /// agent's control, and the state's measures (with those of the step just taken, if `stepped`).
    fn evaluate(&mut self, stepped: bool) {
        let range = self.proximity_range();
        if self.acoustic.is_some() {
            // Controls then come from the states received, not from these lists' pair parts.
            self.search.update(&self.q, range, &mut self.neighbours);
        } else {
            self.world.controller.search_neighbours(
                &mut self.search,
                &self.q,
                range,
                &mut self.neighbours,
                &mut self.scratch,
            );
        }
        // Before the new controls replace the ones the step applied.
        let drift = (!self.drift.is_empty()).then_some(&self.drift[..]);
        let step = stepped.then_some((self.world.dt, &self.p[..], drift, &self.u[..]));
        self.metrics
            .observe_state(&self.world, self.time(), &self.q, &self.neighbours, step);
        if let Some(acoustic) = &mut self.acoustic {
            acoustic.update(self.step, &self.q, &self.p);
            let (c, q, p, known) = (&self.world.controller, &self.q, &self.p, &acoustic.known);
            let goals = self.escape.as_ref().map(Escape::goals);
            // The states received, copied into buffers each thread reuses.
            type Buffers<const D: usize> = (Vec<Vector<D>>, Vec<Vector<D>>);
            let one = |(nq, np): &mut Buffers<D>, (i, ui): (usize, &mut Vector<D>)| {
                nq.clear();
                np.clear();
                nq.extend(known[i].iter().map(|k| k.q));
                np.extend(known[i].iter().map(|k| k.p));
                let goal = goals.map_or(c.target(), |g| g[i]);
                *ui = c.control_one_toward(q[i], p[i], goal, nq, np);
            };
            if q.len() >= PARALLEL_MIN_AGENTS {
                self.u
                    .par_iter_mut()
                    .enumerate()
                    .with_min_len(64)
                    .for_each_init(Buffers::default, one);
            } else {
                let mut buffers = Buffers::default();
                for item in self.u.iter_mut().enumerate() {
                    one(&mut buffers, item);
                }
            }
        } else {
            self.world.controller.control_with_pair_parts(
                &self.q,
                &self.p,
                &self.neighbours,
                &self.scratch,
                self.escape.as_ref().map(Escape::goals),
                &mut self.u,
            );
        }
        if let Some(escape) = &mut self.escape {
            let c = &self.world.controller;
            escape.update(
                &self.q,
                &self.p,
                &self.u,
                c.target(),
                self.world.safe_radius,
                c.obstacles(),
                self.world.dt,
            );
        }
    }

    fn record(&mut self, frames: &mut Frames) {
        let t = self.time();
        frames.push(self.step, t, &self.q, &self.p, &self.u);
        let controller = &self.world.controller;
        if controller.has_moving_obstacles() {
            for o in controller.obstacles() {
                frames.obstacles.extend_from_slice(&o.anchor.0);
            }
        }
        self.metrics.observe_frame(
            &self.world,
            t,
            &self.q,
            &self.neighbours,
            self.lattice_spacing,
        );
    }

    /// Advances `steps` steps. Frames are taken at every step number divisible by `record_every`
    /// (step 0 included, on the first call), each with the state and the control evaluated at it.
    pub fn advance(&mut self, steps: u64, record_every: u64, frames: &mut Frames) {
        if self.q.len() >= PARALLEL_MIN_AGENTS {
            // The loop runs on a pool thread, so each parallel pass splits its work there rather
            // than waking the pool from outside and sleeping until it is done.
            rayon::scope(|_| self.advance_here(steps, record_every, frames));
        } else {
            self.advance_here(steps, record_every, frames);
        }
    }

    fn advance_here(&mut self, steps: u64, record_every: u64, frames: &mut Frames) {
        let every = record_every.max(1);
        let first = self.step + 1;
        let last = self.step + steps;
        let expected = (last / every - (first - 1) / every) as usize + 1;
        frames.reserve(expected, self.q.len() * D);
        if self.step == 0 && self.metrics.series.t.is_empty() {
            self.record(frames);
        }
        for _ in 0..steps {
            if let Some(current) = &self.world.current {
                let t = self.time();
                if self.q.len() >= PARALLEL_MIN_AGENTS {
                    self.q
                        .par_iter()
                        .with_min_len(256)
                        .map(|&qi| current.velocity(qi, t))
                        .collect_into_vec(&mut self.drift);
                } else {
                    self.drift.clear();
                    self.drift
                        .extend(self.q.iter().map(|&qi| current.velocity(qi, t)));
                }
            }
            self.world.vehicle.step(
                &mut self.q,
                &mut self.p,
                &mut self.heading,
                &self.u,
                self.world.dt,
            );
            if self.world.current.is_some() {
                let dt = self.world.dt;
                for (qi, &ci) in self.q.iter_mut().zip(&self.drift) {
                    *qi += ci * dt;
                }
            }
            self.step += 1;
            let t = self.time();
            self.world.controller.set_time(t);
            self.evaluate(true);
            if self.step % every == 0 {
                self.record(frames);
            }
        }
    }
}
