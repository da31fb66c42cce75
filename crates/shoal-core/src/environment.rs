//! Reinforcement-learning environments over a world: B independent copies of one scenario (B "worlds"),
//! stepped together under commanded accelerations given from outside (a policy's) instead of the control
//! law, with observations, rewards, termination and truncation computed here, so a batch of worlds steps
//! in one call without any per-world work in the caller.
//!
//! - **Actions**: one acceleration per AUV (m/s²), shortened to at most a = `max_acceleration` (its
//!   direction kept, as the vehicle's own `a_max` does), then bounded by the vehicle's limits as it
//!   applies it ([`Simulation::step_with_controls`], which also passes it through the world's safety
//!   filter, if it has one); each action is held for `action_repeat` engine steps.
//! - **Observations**: per AUV, a vector of [`EnvironmentSpec::observation_size`] values, all relative and
//!   in SI units: the offset g_i − q_i to its goal (m, D: the target, or its own goal when the agents
//!   have their own), the AUV's velocity through the water p_i (m/s, D); with guidance, the planned way
//!   at the AUV: its direction at the AUV's cell (a unit vector, D) and its length from there to the safe
//!   area (m; where the plan has no way, the straight line to the target);
//!   then, for each of the k nearest neighbours within the proximity range (nearest first, ties by index),
//!   the relative position q_j − q_i (m, D), the relative velocity p_j − p_i (m/s, D) and a flag (1 if
//!   present, 0 for padding, whose other entries are 0); then, for each of the m nearest obstacle surfaces
//!   within `obstacle_range` (smallest signed distance first, ties by index), the signed distance δ to the
//!   surface (m, negative inside), the outward unit normal n̂ at the AUV (D: the surface point is
//!   q − δ n̂) and a flag (padding: δ = `obstacle_range`, n̂ = 0, flag 0).
//! - **Reward** of AUV i for one action (weights in [`RewardWeights`]):
//!   `progress·(d_before − d_after) + arrival·[arrived during it] − collision·[collided during it]
//!   − clearance·max(0, 1 − δ_min/clearance_margin) − effort·Σ‖u‖² dt`, with d the distance to its goal
//!   (m), δ_min the smallest clearance during the action (m) and u the applied command. A collision is a
//!   clearance below `collision_clearance` or a neighbour closer than `collision_separation` (as the
//!   measures count collisions against the scenario's required clearance and separation).
//! - **Episodes** end (terminated) when every AUV has arrived (`end_on_arrival`) or any collided
//!   (`end_on_collision`), and are truncated after `max_steps` actions. A world that ends starts its next
//!   episode in the same call (auto-reset); its last observation is kept in `final_observations`.
//! - **The law as a policy**: [`VecEnvironment::law_actions`] gives what the control law commands at each
//!   world's state, decided as a run decides it; given back unchanged (with `action_repeat` = 1), the
//!   world carries out that decision itself ([`Simulation::step_decided`]), so an episode under the law
//!   is the run, bit for bit.
//! - **Starts**: the scenario's initial state plus Gaussian noise of std `position_jitter` (m) and
//!   `velocity_jitter` (m/s), drawn counter-based from (seed, episode, agent): the same for any thread
//!   count and any batch size. A start inside an obstacle or faster than the vehicle is drawn again.
//!
//! A world's simulation does not take the run's measures ([`Simulation::skip_measures`]): what an
//! environment reports (clearances, collisions, arrivals, rewards) it measures itself, here.
//!
//! Every world is stepped on one thread (rayon spreads the worlds over the pool); nothing a world computes
//! depends on another, so the results are the same bit for bit for any thread count.

use crate::error::{Error, Result};
use crate::obstacles::{Geometry, Obstacle};
use crate::planning::Plan;
use crate::random::{normal, splitmix64};
use crate::simulation::{Decision, Simulation};
use crate::state::state_vectors;
use crate::vector::Vector;
use crate::world::World;
use rayon::prelude::*;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// Weights of the reward's parts (see the module's description); each finite and ≥ 0.
#[derive(Clone, Debug, Deserialize, JsonSchema, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct RewardWeights {
    /// Per metre of progress toward the AUV's goal (1/m).
    pub progress: f64,
    /// Once, when the AUV first enters the safe area.
    pub arrival: f64,
    /// Per action during which the AUV collided.
    pub collision: f64,
    /// Times the clearance penalty, 0 beyond `clearance_margin`, 1 at the surface.
    pub clearance: f64,
    /// Per m²/s³ of control effort Σ‖u‖² dt.
    pub effort: f64,
}

/// An environment over a world, as written in a description (JSON).
#[derive(Clone, Debug, Deserialize, JsonSchema, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct EnvironmentSpec {
    /// k: neighbours observed per AUV.
    pub neighbours: usize,
    /// m: obstacle surfaces observed per AUV.
    pub obstacles: usize,
    /// Obstacle surfaces farther than this are not observed (m), > 0.
    pub obstacle_range: f64,
    /// a: each action is shortened to ‖u‖ ≤ a (m/s²), > 0.
    pub max_acceleration: f64,
    /// Engine steps per action, ≥ 1.
    pub action_repeat: u64,
    /// Actions per episode before it is truncated, ≥ 1.
    pub max_steps: u64,
    /// A clearance below this is a collision with an obstacle (m), finite.
    pub collision_clearance: f64,
    /// Two AUVs closer than this have collided (m), ≥ 0.
    pub collision_separation: f64,
    /// The clearance penalty starts this far from a surface (m), > 0.
    pub clearance_margin: f64,
    pub end_on_arrival: bool,
    pub end_on_collision: bool,
    /// Std of the noise on each start coordinate (m), ≥ 0.
    pub position_jitter: f64,
    /// Std of the noise on each start velocity component (m/s), ≥ 0.
    pub velocity_jitter: f64,
    pub reward: RewardWeights,
}

/// How many times a start is drawn before a world gives up (every draw inside an obstacle).
const START_DRAWS: u64 = 1000;

impl EnvironmentSpec {
    pub fn from_json(text: &str) -> Result<Self> {
        serde_json::from_str(text).map_err(|e| Error::Parse(e.to_string()))
    }

    /// Checks every range; errors name `environment.<field>`.
    pub fn validate(&self) -> Result<()> {
        let key = |f: &str| format!("environment.{f}");
        let check = |f: &str, v: f64, ok: bool, why: &str| {
            if v.is_finite() && ok {
                Ok(())
            } else {
                Err(Error::invalid(key(f), v, why))
            }
        };
        check(
            "obstacle_range",
            self.obstacle_range,
            self.obstacle_range > 0.0,
            "must be a finite distance > 0 m",
        )?;
        check(
            "max_acceleration",
            self.max_acceleration,
            self.max_acceleration > 0.0,
            "must be a finite acceleration > 0 m/s²",
        )?;
        check(
            "collision_clearance",
            self.collision_clearance,
            true,
            "must be finite (m)",
        )?;
        check(
            "collision_separation",
            self.collision_separation,
            self.collision_separation >= 0.0,
            "must be a finite distance ≥ 0 m",
        )?;
        check(
            "clearance_margin",
            self.clearance_margin,
            self.clearance_margin > 0.0,
            "must be a finite distance > 0 m",
        )?;
        check(
            "position_jitter",
            self.position_jitter,
            self.position_jitter >= 0.0,
            "must be a finite std ≥ 0 m",
        )?;
        check(
            "velocity_jitter",
            self.velocity_jitter,
            self.velocity_jitter >= 0.0,
            "must be a finite std ≥ 0 m/s",
        )?;
        let w = &self.reward;
        for (f, v) in [
            ("progress", w.progress),
            ("arrival", w.arrival),
            ("collision", w.collision),
            ("clearance", w.clearance),
            ("effort", w.effort),
        ] {
            check(
                &format!("reward.{f}"),
                v,
                v >= 0.0,
                "must be a finite weight ≥ 0",
            )?;
        }
        if self.action_repeat < 1 {
            return Err(Error::invalid(key("action_repeat"), 0, "must be ≥ 1 step"));
        }
        if self.max_steps < 1 {
            return Err(Error::invalid(key("max_steps"), 0, "must be ≥ 1 action"));
        }
        Ok(())
    }

    /// Values observed per AUV in `dim` dimensions: 2D + k(2D + 1) + m(D + 2), and D + 1 more in a
    /// world with guidance (`guided`).
    pub fn observation_size(&self, dim: usize, guided: bool) -> usize {
        let way = if guided { dim + 1 } else { 0 };
        2 * dim + way + self.neighbours * (2 * dim + 1) + self.obstacles * (dim + 2)
    }
}

/// What one action did to each AUV of a world (one entry per AUV).
#[derive(Clone, Debug, Default)]
struct Outcome {
    reward: Vec<f64>,
    collided: Vec<bool>,
    /// Smallest clearance during the action (m); +∞ without obstacles.
    clearance: Vec<f64>,
    /// Whether the AUV has arrived in the episode, as the action left it.
    arrived: Vec<bool>,
    terminated: bool,
    truncated: bool,
}

impl Outcome {
    /// As at the start of an action of n AUVs, in the buffers it has.
    fn start(&mut self, n: usize) {
        for (part, value) in [
            (&mut self.reward, 0.0),
            (&mut self.clearance, f64::INFINITY),
        ] {
            part.clear();
            part.resize(n, value);
        }
        self.collided.clear();
        self.collided.resize(n, false);
        (self.terminated, self.truncated) = (false, false);
    }
}

/// One world of a batch: its simulation and where its episode is.
struct Episode<const D: usize> {
    sim: Simulation<D>,
    seed: u64,
    episode: u64,
    steps: u64,
    /// Whether each AUV has been within the safe area in this episode.
    arrived: Vec<bool>,
    observation: Vec<f64>,
    final_observation: Vec<f64>,
    outcome: Outcome,
    /// The law's decision at the current state, once asked for ([`VecEnvironment::law_actions`]).
    decision: Option<Decision<D>>,
    /// Scratch of the observation: (distance², index) of candidates.
    nearest: Vec<(f64, u32)>,
    /// Each AUV's distance to its goal at the current state (m).
    distances: Vec<f64>,
    /// Buffers an action reuses: the outcome before the last, the commands, the distances and whether
    /// each AUV had arrived, before the action.
    spare: Outcome,
    controls: Vec<Vector<D>>,
    before: Vec<f64>,
    arrived_before: Vec<bool>,
}

/// B worlds of one scenario, stepped together (see the module's description).
pub struct VecEnvironment<const D: usize> {
    spec: EnvironmentSpec,
    start_q: Vec<Vector<D>>,
    start_p: Vec<Vector<D>>,
    worlds: Vec<Episode<D>>,
}

impl<const D: usize> VecEnvironment<D> {
    /// `batch` worlds of `world`, starting from positions `q` (m) and velocities `p` (m/s), flat (N·D,),
    /// before the jitter; world b begins episode 0 of seed b.
    pub fn new(
        world: &World<D>,
        q: &[f64],
        p: &[f64],
        spec: EnvironmentSpec,
        batch: usize,
    ) -> Result<Self> {
        spec.validate()?;
        if batch < 1 {
            return Err(Error::invalid("batch", batch, "must be ≥ 1 world"));
        }
        if world.navigation.is_some() {
            // A policy is given the true state and its actions are applied as given.
            return Err(Error::invalid(
                "navigation",
                "on",
                "is not modelled in environments, which observe and act on the true state: remove [navigation]",
            ));
        }
        // Each episode's start (these plus the jitter) is checked as it is drawn.
        let (start_q, start_p) = state_vectors::<D>(q, p)?;
        let n = start_q.len();
        let mut env = VecEnvironment {
            spec,
            start_q,
            start_p,
            worlds: Vec::with_capacity(batch),
        };
        for b in 0..batch {
            let (q, p) = env.start(world, b as u64, 0)?;
            let mut episode = Episode {
                sim: Simulation::new(world.clone(), &q, &p)?,
                seed: b as u64,
                episode: 0,
                steps: 0,
                arrived: vec![false; n],
                observation: Vec::new(),
                final_observation: Vec::new(),
                outcome: Outcome::default(),
                decision: None,
                nearest: Vec::new(),
                spare: Outcome::default(),
                controls: Vec::new(),
                distances: Vec::new(),
                before: Vec::new(),
                arrived_before: Vec::new(),
            };
            episode.sim.skip_measures(); // what an environment measures, it measures itself
            episode.begin(&env.spec);
            env.worlds.push(episode);
        }
        Ok(env)
    }

    pub fn spec(&self) -> &EnvironmentSpec {
        &self.spec
    }

    pub fn batch(&self) -> usize {
        self.worlds.len()
    }

    pub fn agents(&self) -> usize {
        self.start_q.len()
    }

    /// The start of episode `episode` of `seed`: the scenario's state plus the jitter, flat (N·D,) each.
    fn start(&self, world: &World<D>, seed: u64, episode: u64) -> Result<(Vec<f64>, Vec<f64>)> {
        start_state(
            world,
            &self.spec,
            &self.start_q,
            &self.start_p,
            seed,
            episode,
        )
    }

    /// Starts episode 0 of `seeds[b]` in world b (one seed per world).
    pub fn reset(&mut self, seeds: &[u64]) -> Result<()> {
        if seeds.len() != self.worlds.len() {
            return Err(Error::Shape(format!(
                "{} seeds for {} worlds",
                seeds.len(),
                self.worlds.len()
            )));
        }
        let (spec, q0, p0) = (&self.spec, &self.start_q, &self.start_p);
        self.worlds
            .par_iter_mut()
            .zip(seeds.par_iter())
            .try_for_each(|(w, &seed)| {
                w.seed = seed;
                w.episode = 0;
                w.restart(spec, q0, p0)
            })
    }

    /// Values each AUV observes (see the module's description).
    pub fn observation_size(&self) -> usize {
        let guided = self.worlds[0].sim.state().guidance.is_some();
        self.spec.observation_size(D, guided)
    }

    /// What the control law commands every AUV of every world at its current state (B·N·D,) m/s², flat
    /// (B, N, D), as a run decides it (the guidance's goals, the filter, the escape); the worlds are
    /// unchanged. Given back unchanged as the next actions, with `action_repeat` = 1, they are carried
    /// out as the run's own step: an episode under them is the run, bit for bit.
    pub fn law_actions(&mut self) -> Vec<f64> {
        self.worlds.par_iter_mut().for_each(|w| {
            if w.decision.is_none() {
                w.decision = Some(w.sim.law_decision());
            }
        });
        self.worlds
            .iter()
            .flat_map(|w| w.decision.iter().flat_map(|d| d.commands()))
            .flat_map(|u| u.0)
            .collect()
    }

    /// One action of every AUV of every world: `actions` (B·N·D,) m/s², flat row-major (B, N, D).
    /// Worlds whose episode ends start the next one (auto-reset).
    pub fn step(&mut self, actions: &[f64]) -> Result<()> {
        let nd = self.agents() * D;
        if actions.len() != self.worlds.len() * nd {
            return Err(Error::Shape(format!(
                "actions hold {} values, expected B·N·D = {}·{}·{D}",
                actions.len(),
                self.worlds.len(),
                self.agents()
            )));
        }
        if let Some(k) = actions.iter().position(|a| a.is_nan()) {
            return Err(Error::invalid(
                format!("actions[{}]", k / nd),
                "NaN",
                "must be a number (m/s²)",
            ));
        }
        let (spec, q0, p0) = (&self.spec, &self.start_q, &self.start_p);
        self.worlds
            .par_iter_mut()
            .zip(actions.par_chunks(nd))
            .try_for_each(|(w, a)| w.act(spec, a, q0, p0))
    }

    /// Observations (B·N·O,) after the last call, flat (B, N, O).
    pub fn observations(&self) -> Vec<f64> {
        self.gather(|w| &w.observation)
    }

    /// The last observation of each world's episode that ended in the last step (B·N·O,); the rows of
    /// worlds that did not end are those of their current observation.
    pub fn final_observations(&self) -> Vec<f64> {
        self.gather(|w| {
            if w.outcome.terminated || w.outcome.truncated {
                &w.final_observation
            } else {
                &w.observation
            }
        })
    }

    fn gather<'a>(&'a self, part: impl Fn(&'a Episode<D>) -> &'a Vec<f64>) -> Vec<f64> {
        let size = self.observation_size();
        let mut out = Vec::with_capacity(self.worlds.len() * self.agents() * size);
        for w in &self.worlds {
            out.extend_from_slice(part(w));
        }
        out
    }

    /// One value per AUV of every world from the last action's outcome (B·N,).
    fn per_agent<T: Copy>(&self, part: impl Fn(&Outcome) -> &[T]) -> Vec<T> {
        self.worlds
            .iter()
            .flat_map(|w| part(&w.outcome).iter().copied())
            .collect()
    }

    /// Each AUV's reward for the last action (B·N,).
    pub fn rewards(&self) -> Vec<f64> {
        self.per_agent(|o| &o.reward)
    }

    /// Whether each AUV collided during the last action (B·N,).
    pub fn collisions(&self) -> Vec<bool> {
        self.per_agent(|o| &o.collided)
    }

    /// Each AUV's smallest clearance during the last action (B·N,) m; +∞ without obstacles.
    pub fn clearances(&self) -> Vec<f64> {
        self.per_agent(|o| &o.clearance)
    }

    /// Whether each AUV has arrived in the episode that the last action ended or continued (B·N,).
    pub fn arrivals(&self) -> Vec<bool> {
        self.per_agent(|o| &o.arrived)
    }

    /// Whether each world's episode ended by termination / by truncation in the last step (B,).
    pub fn terminated(&self) -> Vec<bool> {
        self.worlds.iter().map(|w| w.outcome.terminated).collect()
    }

    pub fn truncated(&self) -> Vec<bool> {
        self.worlds.iter().map(|w| w.outcome.truncated).collect()
    }

    /// Actions taken in each world's current episode (B,).
    pub fn episode_steps(&self) -> Vec<u64> {
        self.worlds.iter().map(|w| w.steps).collect()
    }

    /// Each world's (seed, episode number).
    pub fn episodes(&self) -> Vec<(u64, u64)> {
        self.worlds.iter().map(|w| (w.seed, w.episode)).collect()
    }

    /// World b's simulation (its true state: positions, velocities, time, measures).
    pub fn simulation(&self, b: usize) -> &Simulation<D> {
        &self.worlds[b].sim
    }
}

/// Start of episode `episode` of `seed` from the scenario's start `q0`, `p0`, drawn again while it is
/// refused (inside an obstacle, faster than the vehicle).
fn start_state<const D: usize>(
    world: &World<D>,
    spec: &EnvironmentSpec,
    q0: &[Vector<D>],
    p0: &[Vector<D>],
    seed: u64,
    episode: u64,
) -> Result<(Vec<f64>, Vec<f64>)> {
    let flat = |v: &[Vector<D>]| v.iter().flat_map(|x| x.0).collect::<Vec<f64>>();
    if spec.position_jitter == 0.0 && spec.velocity_jitter == 0.0 {
        return Ok((flat(q0), flat(p0)));
    }
    let mut last = None;
    for draw in 0..START_DRAWS {
        let stream = splitmix64(seed ^ splitmix64(draw));
        let noisy = |v: &[Vector<D>], kind: u64, std: f64| -> Vec<Vector<D>> {
            v.iter()
                .enumerate()
                .map(|(i, &x)| {
                    let mut y = x;
                    if std > 0.0 {
                        for d in 0..D {
                            y.0[d] += std * normal(stream, episode, i as u64, kind, d as u64);
                        }
                    }
                    y
                })
                .collect()
        };
        let q = noisy(q0, 0, spec.position_jitter);
        let p = noisy(p0, 1, spec.velocity_jitter);
        match world.check_state(&q, &p) {
            Ok(()) => return Ok((flat(&q), flat(&p))),
            Err(e) => last = Some(e),
        }
    }
    Err(Error::invalid(
        "environment.position_jitter",
        spec.position_jitter,
        format!(
            "{START_DRAWS} jittered starts of seed {seed}, episode {episode} were all refused: {}",
            last.map_or_else(String::new, |e| e.to_string())
        ),
    ))
}

/// The planned way at q (m): its direction at q's cell (a unit vector, the field's descent) and its length
/// from that cell to the safe area (m); where the plan has none (a blocked cell, outside its grid, at the
/// target), the straight line to the target.
fn way<const D: usize>(plan: &Plan<D>, q: Vector<D>) -> (Vector<D>, f64) {
    if let Some(cell) = plan.grid.locate(q) {
        // The steering is the descent's unit vector times the length (see `Plan::steering`).
        let descent = Vector(plan.steer[cell].map(f64::from));
        let norm = descent.norm();
        if norm.is_finite() && norm > 0.0 && plan.cost[cell].is_finite() {
            return (descent * (1.0 / norm), plan.cost[cell]);
        }
    }
    let straight = plan.target - q;
    (straight.unit_or_zero(), straight.norm())
}

/// Whether `action` (N·D,) is `commands`, bit for bit.
fn same_commands<const D: usize>(commands: &[Vector<D>], action: &[f64]) -> bool {
    commands.len() * D == action.len()
        && commands
            .iter()
            .flat_map(|u| u.0)
            .zip(action)
            .all(|(a, &b)| a.to_bits() == b.to_bits())
}

impl<const D: usize> Episode<D> {
    /// Starts episode `self.episode` of `self.seed`.
    fn restart(
        &mut self,
        spec: &EnvironmentSpec,
        q0: &[Vector<D>],
        p0: &[Vector<D>],
    ) -> Result<()> {
        let (q, p) = start_state(self.sim.world(), spec, q0, p0, self.seed, self.episode)?;
        self.sim.restart(&q, &p)?;
        self.begin(spec);
        Ok(())
    }

    /// The bookkeeping of a new episode, from the simulation's start.
    fn begin(&mut self, spec: &EnvironmentSpec) {
        self.steps = 0;
        self.decision = None;
        let (goals, r2) = (self.sim.goals(), self.arrival_radius_squared());
        for ((a, &q), &g) in self.arrived.iter_mut().zip(self.sim.positions()).zip(goals) {
            *a = (q - g).norm_squared() <= r2;
        }
        self.distances.clear();
        self.distances.extend(
            self.sim
                .positions()
                .iter()
                .zip(goals)
                .map(|(&q, &g)| (q - g).norm()),
        );
        let n = self.arrived.len();
        self.outcome = Outcome {
            reward: vec![0.0; n],
            collided: vec![false; n],
            clearance: vec![f64::INFINITY; n],
            arrived: self.arrived.clone(),
            terminated: false,
            truncated: false,
        };
        self.observe(spec);
    }

    /// R_safe² (m²): an AUV has arrived within R_safe of its goal.
    fn arrival_radius_squared(&self) -> f64 {
        let r = self.sim.world().safe_radius;
        r * r
    }

    /// Applies one action (N·D,), held for `action_repeat` steps, measures it, and starts the next
    /// episode if this one ended.
    fn act(
        &mut self,
        spec: &EnvironmentSpec,
        action: &[f64],
        q0: &[Vector<D>],
        p0: &[Vector<D>],
    ) -> Result<()> {
        let a = spec.max_acceleration;
        let mut u = std::mem::take(&mut self.controls);
        u.clear();
        u.extend(action.chunks_exact(D).map(|c| {
            let v = Vector::from_slice(c);
            let norm = v.norm();
            if norm > a {
                v * (a / norm) // as the vehicle's own a_max: shortened, direction kept
            } else {
                v
            }
        }));
        let n = u.len();
        let r2 = self.arrival_radius_squared();
        // The distances at the state the action starts from, as the last action or the start left them.
        let mut before = std::mem::take(&mut self.before);
        std::mem::swap(&mut before, &mut self.distances);
        self.distances.clear();
        let mut arrived_before = std::mem::take(&mut self.arrived_before);
        arrived_before.clone_from(&self.arrived);
        let mut outcome = std::mem::take(&mut self.spare);
        outcome.start(n);
        let dt = self.sim.world().dt;
        let sep2 = spec.collision_separation * spec.collision_separation;
        let mut decision = self
            .decision
            .take()
            .filter(|d| same_commands(d.commands(), action));
        for _ in 0..spec.action_repeat {
            // The numeric guard stops a world whose state diverges: an error, not a NaN observed.
            match decision.take() {
                Some(d) => self.sim.step_decided(d)?,
                None => self.sim.step_with_controls(&u)?,
            }
            let (q, goals) = (self.sim.positions(), self.sim.goals());
            let obstacles = &self.sim.state().obstacles;
            let neighbours = self.sim.neighbours();
            for i in 0..n {
                let clearance = smallest_clearance(obstacles, q[i]);
                let c = &mut outcome.clearance[i];
                *c = c.min(clearance);
                if clearance < spec.collision_clearance || neighbours.nearest_squared(i) < sep2 {
                    outcome.collided[i] = true;
                }
                if (q[i] - goals[i]).norm_squared() <= r2 {
                    self.arrived[i] = true;
                }
                outcome.reward[i] -= spec.reward.effort * u[i].norm_squared() * dt;
            }
        }
        let w = &spec.reward;
        let goals = self.sim.goals();
        for (i, &q) in self.sim.positions().iter().enumerate() {
            let distance = (q - goals[i]).norm();
            self.distances.push(distance);
            let r = &mut outcome.reward[i];
            *r += w.progress * (before[i] - distance);
            if self.arrived[i] && !arrived_before[i] {
                *r += w.arrival;
            }
            if outcome.collided[i] {
                *r -= w.collision;
            }
            let shortfall = 1.0 - outcome.clearance[i] / spec.clearance_margin;
            if shortfall > 0.0 {
                *r -= w.clearance * shortfall;
            }
        }
        self.steps += 1;
        let all_arrived = self.arrived.iter().all(|&a| a);
        let collided = outcome.collided.iter().any(|&c| c);
        outcome.terminated =
            (spec.end_on_arrival && all_arrived) || (spec.end_on_collision && collided);
        outcome.truncated = !outcome.terminated && self.steps >= spec.max_steps;
        outcome.arrived.clone_from(&self.arrived);
        (self.controls, self.before, self.arrived_before) = (u, before, arrived_before);
        self.observe(spec);
        if outcome.terminated || outcome.truncated {
            std::mem::swap(&mut self.observation, &mut self.final_observation);
            self.episode += 1;
            self.restart(spec, q0, p0)?;
        }
        self.spare = std::mem::replace(&mut self.outcome, outcome);
        Ok(())
    }

    /// Writes every AUV's observation at the current state (see the module's description), every
    /// value of it, padding included, in one pass over the AUVs.
    fn observe(&mut self, spec: &EnvironmentSpec) {
        let (q, p, goals) = (
            self.sim.positions(),
            self.sim.velocities(),
            self.sim.goals(),
        );
        let obstacles = &self.sim.state().obstacles;
        let guidance = self.sim.state().guidance.as_ref();
        let neighbours = self.sim.neighbours();
        let size = spec.observation_size(D, guidance.is_some());
        let (k, m) = (spec.neighbours, spec.obstacles);
        let out = &mut self.observation;
        out.resize(q.len() * size, 0.0);
        let nearest = &mut self.nearest;
        for (i, row) in out.chunks_exact_mut(size).enumerate() {
            let mut row = Row { row, at: 0 };
            row.put(&(goals[i] - q[i]).0);
            row.put(&p[i].0);
            if let Some(guidance) = guidance {
                let (direction, length) = way(guidance.plan_of(i), q[i]);
                row.put(&direction.0);
                row.put(&[length]);
            }
            // The k nearest by (distance², index): the list is in index order, so each goes after
            // those as near.
            nearest.clear();
            for &j in neighbours.of(i) {
                let d2 = (q[j as usize] - q[i]).norm_squared();
                insert_nearest(nearest, k, (d2, j));
            }
            for &(_, j) in nearest.iter() {
                let j = j as usize;
                row.put(&(q[j] - q[i]).0);
                row.put(&(p[j] - p[i]).0);
                row.put(&[1.0]);
            }
            row.zeros((k - nearest.len()) * (2 * D + 1));
            if m == 0 {
                continue;
            }
            nearest.clear();
            for (o, obstacle) in obstacles.iter().enumerate() {
                if !within(obstacle, q[i], spec.obstacle_range) {
                    continue;
                }
                let delta = obstacle.clearance(q[i]);
                if delta <= spec.obstacle_range {
                    insert_nearest(nearest, m, (delta, o as u32));
                }
            }
            for &(_, o) in nearest.iter() {
                let surface = obstacles[o as usize].closest(q[i]);
                row.put(&[surface.delta]);
                row.put(&surface.normal.0);
                row.put(&[1.0]);
            }
            for _ in nearest.len()..m {
                row.put(&[spec.obstacle_range]);
                row.zeros(D + 1);
            }
        }
    }
}

/// Puts `entry` (a key, an index) among the `keep` smallest of `kept` (sorted by key, then index),
/// after those of an equal key: given in increasing index order, the entries stay sorted by (key,
/// index), as sorting them all would leave them, and only the first `keep` are held.
#[inline]
fn insert_nearest(kept: &mut Vec<(f64, u32)>, keep: usize, entry: (f64, u32)) {
    let mut at = kept.len();
    while at > 0 && kept[at - 1].0.total_cmp(&entry.0).is_gt() {
        at -= 1;
    }
    if at >= keep {
        return;
    }
    if kept.len() < keep {
        kept.push(entry);
    }
    // The few held are shifted one by one: no call to move memory.
    for t in (at + 1..kept.len()).rev() {
        kept[t] = kept[t - 1];
    }
    kept[at] = entry;
}

/// One AUV's observation as it is written, part after part.
struct Row<'a> {
    row: &'a mut [f64],
    at: usize,
}

impl Row<'_> {
    fn put(&mut self, values: &[f64]) {
        self.row[self.at..self.at + values.len()].copy_from_slice(values);
        self.at += values.len();
    }

    /// Writes `n` zeros (padding).
    fn zeros(&mut self, n: usize) {
        self.row[self.at..self.at + n].fill(0.0);
        self.at += n;
    }
}

/// Whether obstacle `o` may be within `range` (m) of `q` (m): false only for a disc whose centre is
/// farther than R plus that (with room for rounding), whose root is then not taken.
fn within<const D: usize>(o: &Obstacle<D>, q: Vector<D>, range: f64) -> bool {
    match o.shape.round() {
        Some((centre, radius)) => {
            let reach = range + radius;
            reach <= 0.0 || (q - centre).norm_squared() <= reach * reach * (1.0 + 1e-9)
        }
        None => true,
    }
}

/// The smallest clearance (m) of `q` (m) from any of `obstacles` (+∞ without), as
/// [`crate::obstacles::nearest_surface`] finds it: a disc farther than R plus the smallest so far (with
/// room for rounding) cannot lower it, and its root is not taken.
fn smallest_clearance<const D: usize>(obstacles: &[Obstacle<D>], q: Vector<D>) -> f64 {
    let mut best = f64::INFINITY;
    for o in obstacles {
        if let Some((centre, radius)) = o.shape.round() {
            let reach = best + radius;
            if reach > 0.0 && (q - centre).norm_squared() > reach * reach * (1.0 + 1e-9) {
                continue;
            }
        }
        best = best.min(o.clearance(q));
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::WorldSpec;

    fn world() -> World<2> {
        let spec = WorldSpec::from_json(
            r#"{"dim": 2, "dt": 0.05,
                "target": {"position": [60.0, 0.0], "safe_radius": 5.0},
                "obstacles": [{"type": "disc", "centre": [30.0, 0.0], "radius": 4.0}],
                "terms": [{"type": "damping", "c2_gamma": 1.0}]}"#,
        )
        .unwrap();
        World::new(&spec).unwrap()
    }

    fn spec() -> EnvironmentSpec {
        EnvironmentSpec {
            neighbours: 1,
            obstacles: 1,
            obstacle_range: 50.0,
            max_acceleration: 1.0,
            action_repeat: 2,
            max_steps: 5,
            collision_clearance: 0.0,
            collision_separation: 0.0,
            clearance_margin: 5.0,
            end_on_arrival: true,
            end_on_collision: true,
            position_jitter: 0.5,
            velocity_jitter: 0.0,
            reward: RewardWeights {
                progress: 1.0,
                arrival: 10.0,
                collision: 100.0,
                clearance: 1.0,
                effort: 0.01,
            },
        }
    }

    #[test]
    fn an_obstacle_is_observed_at_its_signed_distance_and_padding_is_marked() {
        let mut s = spec();
        s.position_jitter = 0.0;
        let env = VecEnvironment::new(&world(), &[0.0, 0.0, 0.0, 3.0], &[0.0; 4], s, 1).unwrap();
        let o = env.observations();
        let size = env.spec().observation_size(2, false);
        assert_eq!(o.len(), 2 * size);
        assert_eq!(&o[0..4], &[60.0, 0.0, 0.0, 0.0], "target offset, velocity");
        assert_eq!(
            &o[4..9],
            &[0.0, 3.0, 0.0, 0.0, 1.0],
            "the neighbour 3 m above"
        );
        assert_eq!(
            &o[9..13],
            &[26.0, -1.0, 0.0, 1.0],
            "the disc's surface 26 m ahead"
        );
    }

    #[test]
    fn the_nearest_kept_are_the_first_of_all_sorted_by_key_then_index() {
        // Keys with many ties (a few values), given in index order, kept 0 to 6 at a time.
        let mut state = 1u64;
        for keep in 0..7 {
            for count in 0..12u32 {
                let entries: Vec<(f64, u32)> = (0..count)
                    .map(|j| {
                        state += 1;
                        (
                            (crate::random::uniform(5, state, 0, 0, 0) * 4.0).floor() - 1.0,
                            j,
                        )
                    })
                    .collect();
                let mut kept = Vec::new();
                for &e in &entries {
                    insert_nearest(&mut kept, keep, e);
                }
                let mut sorted = entries.clone();
                sorted.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
                sorted.truncate(keep);
                assert_eq!(kept, sorted, "keep {keep} of {entries:?}");
            }
        }
    }

    #[test]
    fn actions_are_bounded_and_episodes_are_truncated_then_restarted() {
        let mut env = VecEnvironment::new(&world(), &[0.0, 0.0], &[0.0, 0.0], spec(), 3).unwrap();
        for step in 1..=5 {
            env.step(&[100.0, 0.0, 1.0, 0.0, 0.0, 0.0]).unwrap();
            assert_eq!(env.truncated(), vec![step == 5; 3]);
        }
        // Bounded to 1 m/s²: after 10 steps of 0.05 s the speed is 0.5 m/s (the law's damping is not applied).
        assert_eq!(env.episodes(), vec![(0, 1), (1, 1), (2, 1)]);
        assert_eq!(env.episode_steps(), vec![0, 0, 0]);
        let last = env.final_observations();
        assert!(
            (last[2] - 0.5).abs() < 1e-12,
            "world 0 sped up at 1 m/s²: {}",
            last[2]
        );
        assert_eq!(
            last[2],
            last[2 + env.spec().observation_size(2, false)],
            "100 and 1 clip alike"
        );
    }

    #[test]
    fn starts_depend_on_the_seed_and_episode_only() {
        let mut a = VecEnvironment::new(&world(), &[0.0, 0.0], &[0.0, 0.0], spec(), 2).unwrap();
        let mut b = VecEnvironment::new(&world(), &[0.0, 0.0], &[0.0, 0.0], spec(), 5).unwrap();
        a.reset(&[7, 8]).unwrap();
        b.reset(&[1, 8, 3, 7, 8]).unwrap();
        let (oa, ob) = (a.observations(), b.observations());
        let size = a.spec().observation_size(2, false);
        assert_eq!(oa[size..2 * size], ob[size..2 * size]);
        assert_eq!(oa[0..size], ob[3 * size..4 * size]);
        assert_ne!(oa[0..size], oa[size..2 * size]);
    }

    #[test]
    fn the_law_given_from_outside_moves_the_swarm_as_the_law_itself() {
        let (q, p) = ([0.0, 0.0, 1.0, 2.5], [1.0, 0.0, 0.5, 0.5]);
        let mut by_law = Simulation::new(world(), &q, &p).unwrap();
        let mut given = Simulation::new(world(), &q, &p).unwrap();
        for _ in 0..200 {
            let u = by_law.controls().to_vec();
            by_law.step();
            given.step_with_controls(&u).unwrap();
            assert_eq!(by_law.positions(), given.positions());
            assert_eq!(by_law.velocities(), given.velocities());
        }
        let (a, b) = (&by_law.metrics().agents[1], &given.metrics().agents[1]);
        assert_eq!(a.control_effort, b.control_effort);
        assert_eq!(a.min_clearance, b.min_clearance);
    }

    #[test]
    fn a_simulation_without_its_measures_moves_as_one_with_them() {
        let (q, p) = ([0.0, 0.0, 1.0, 2.5], [1.0, 0.0, 0.5, 0.5]);
        let mut measured = Simulation::new(world(), &q, &p).unwrap();
        let mut unmeasured = Simulation::new(world(), &q, &p).unwrap();
        unmeasured.skip_measures();
        for _ in 0..100 {
            let u = measured.controls().to_vec();
            measured.step_with_controls(&u).unwrap();
            unmeasured.step_with_controls(&u).unwrap();
            assert_eq!(measured.positions(), unmeasured.positions());
            assert_eq!(measured.velocities(), unmeasured.velocities());
        }
        assert!(measured.metrics().agents[1].path_length > 0.0);
        assert_eq!(unmeasured.metrics().agents[1].path_length, 0.0);
    }

    #[test]
    fn the_laws_decision_is_carried_out_as_the_run_and_only_at_its_own_step() {
        let (q, p) = ([0.0, 0.0, 1.0, 2.5], [1.0, 0.0, 0.5, 0.5]);
        let mut run = Simulation::new(world(), &q, &p).unwrap();
        let mut decided = Simulation::new(world(), &q, &p).unwrap();
        for k in 0..100 {
            if k % 2 == 1 {
                // A policy's step in between: the next decision is the law's, made anew.
                let u = run.controls().to_vec();
                run.step();
                decided.step_with_controls(&u).unwrap();
            } else {
                let decision = decided.law_decision();
                assert_eq!(decision.commands(), run.controls());
                run.step();
                decided.step_decided(decision).unwrap();
            }
            assert_eq!(run.positions(), decided.positions());
        }
        let stale = decided.law_decision();
        decided.step();
        let err = decided.step_decided(stale).unwrap_err();
        assert!(err.to_string().contains("was made at step 100"), "{err}");
    }

    #[test]
    fn bad_actions_and_specs_are_refused_with_their_key() {
        let mut env = VecEnvironment::new(&world(), &[0.0, 0.0], &[0.0, 0.0], spec(), 1).unwrap();
        assert!(matches!(env.step(&[0.0]), Err(Error::Shape(_))));
        let err = env.step(&[f64::NAN, 0.0]).unwrap_err();
        assert!(err.to_string().contains("actions[0]"), "{err}");
        let mut s = spec();
        s.reward.effort = -1.0;
        let err = VecEnvironment::new(&world(), &[0.0, 0.0], &[0.0, 0.0], s, 1)
            .err()
            .unwrap();
        assert!(
            err.to_string().contains("environment.reward.effort"),
            "{err}"
        );
    }
}
