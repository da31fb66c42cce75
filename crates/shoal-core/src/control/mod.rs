//! The control law as data: `u_i = Σ_terms term(i)`, each term a value of [`Term`], evaluated in list order.
//!
//! Every term reads the same read-only state, so the terms of all agents can be computed in any order
//! (and in parallel) before any agent moves; each agent's sum runs in a fixed order, so the result is the
//! same for any thread count.

mod beta;
mod formation;
mod repulsion;
mod target;

pub use beta::BetaAgents;
pub use formation::{Formation, PairPart};
pub use repulsion::{
    ExponentialRepulsion, GeCuiRepulsion, KhatibRepulsion, PaperLiteralRepulsion, VelocityRepulsion,
};
pub use target::{ClassicAttraction, Damping, ExponentialAttraction, GammaAgent};

use crate::error::{Error, Result};
use crate::neighbors::{Neighbours, VerletLists};
use crate::obstacles::{Obstacle, ObstacleIndex};
use crate::vector::Vector;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Below this many agents a step runs on one thread: forking costs more than it saves.
pub const PARALLEL_MIN_AGENTS: usize = 512;

/// One term of the control law. In a world description: `{"type": "formation", "c1_alpha": ..., ...}`.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(tag = "type", rename_all = "snake_case")]
pub enum Term {
    Formation(Formation),
    ExponentialAttraction(ExponentialAttraction),
    ClassicAttraction(ClassicAttraction),
    GammaAgent(GammaAgent),
    Damping(Damping),
    ExponentialRepulsion(ExponentialRepulsion),
    VelocityRepulsion(VelocityRepulsion),
    KhatibRepulsion(KhatibRepulsion),
    PaperLiteralRepulsion(PaperLiteralRepulsion),
    GeCuiRepulsion(GeCuiRepulsion),
    BetaAgents(BetaAgents),
}

/// A term with its derived constants computed once.
#[derive(Clone, Debug)]
enum Prepared {
    Formation(formation::PreparedFormation),
    ExponentialAttraction(target::PreparedAttraction),
    ClassicAttraction(ClassicAttraction),
    GammaAgent(GammaAgent),
    Damping(Damping),
    ExponentialRepulsion(repulsion::PreparedExponentialRepulsion),
    VelocityRepulsion(repulsion::PreparedVelocityRepulsion),
    KhatibRepulsion(KhatibRepulsion),
    PaperLiteralRepulsion(PaperLiteralRepulsion),
    GeCuiRepulsion(GeCuiRepulsion),
    BetaAgents(beta::PreparedBeta),
}

impl Term {
    /// The term's name as written in a world description.
    pub fn name(&self) -> &'static str {
        match self {
            Term::Formation(_) => "formation",
            Term::ExponentialAttraction(_) => "exponential_attraction",
            Term::ClassicAttraction(_) => "classic_attraction",
            Term::GammaAgent(_) => "gamma_agent",
            Term::Damping(_) => "damping",
            Term::ExponentialRepulsion(_) => "exponential_repulsion",
            Term::VelocityRepulsion(_) => "velocity_repulsion",
            Term::KhatibRepulsion(_) => "khatib_repulsion",
            Term::PaperLiteralRepulsion(_) => "paper_literal_repulsion",
            Term::GeCuiRepulsion(_) => "ge_cui_repulsion",
            Term::BetaAgents(_) => "beta_agents",
        }
    }

    fn prepare<const D: usize>(&self, key: &str, obstacles: &[Obstacle<D>]) -> Result<Prepared> {
        Ok(match self {
            Term::Formation(t) => {
                t.validate(key)?;
                Prepared::Formation(t.prepare())
            }
            Term::ExponentialAttraction(t) => {
                t.validate(key)?;
                Prepared::ExponentialAttraction(t.prepare())
            }
            Term::ClassicAttraction(t) => {
                t.validate(key)?;
                Prepared::ClassicAttraction(t.clone())
            }
            Term::GammaAgent(t) => {
                t.validate(key)?;
                Prepared::GammaAgent(t.clone())
            }
            Term::Damping(t) => {
                t.validate(key)?;
                Prepared::Damping(t.clone())
            }
            Term::ExponentialRepulsion(t) => {
                t.validate(key)?;
                Prepared::ExponentialRepulsion(t.prepare(obstacles))
            }
            Term::VelocityRepulsion(t) => {
                t.validate(key)?;
                Prepared::VelocityRepulsion(t.prepare(obstacles))
            }
            Term::KhatibRepulsion(t) => {
                t.validate(key)?;
                Prepared::KhatibRepulsion(t.clone())
            }
            Term::PaperLiteralRepulsion(t) => {
                t.validate(key)?;
                Prepared::PaperLiteralRepulsion(t.clone())
            }
            Term::GeCuiRepulsion(t) => {
                t.validate(key)?;
                Prepared::GeCuiRepulsion(t.clone())
            }
            Term::BetaAgents(t) => {
                t.validate(key)?;
                Prepared::BetaAgents(t.prepare())
            }
        })
    }
}

impl Prepared {
    /// Up to which ρ (m) this term can act on an agent near obstacle k (for a disc, the distance from its
    /// centre): 0 for terms that ignore obstacles, None if unbounded.
    fn reach<const D: usize>(&self, k: usize, obstacle: &Obstacle<D>) -> Option<f64> {
        match self {
            Prepared::ExponentialRepulsion(t) => Some(t.reach(k)),
            Prepared::VelocityRepulsion(t) => Some(t.reach(k)),
            Prepared::KhatibRepulsion(t) => Some(t.rho0),
            Prepared::GeCuiRepulsion(t) => Some(t.rho0),
            Prepared::BetaAgents(t) => Some(obstacle.r_ref + t.r_prime()),
            Prepared::PaperLiteralRepulsion(_) => None,
            _ => Some(0.0),
        }
    }

    #[inline]
    fn eval<const D: usize>(&self, agent: &Agent<'_, D>) -> Vector<D> {
        match self {
            Prepared::Formation(t) => t.eval(agent),
            Prepared::ExponentialAttraction(t) => t.eval(agent),
            Prepared::ClassicAttraction(t) => t.eval(agent),
            Prepared::GammaAgent(t) => t.eval(agent),
            Prepared::Damping(t) => t.eval(agent),
            Prepared::ExponentialRepulsion(t) => t.eval(agent),
            Prepared::VelocityRepulsion(t) => t.eval(agent),
            Prepared::KhatibRepulsion(t) => t.eval(agent),
            Prepared::PaperLiteralRepulsion(t) => t.eval(agent),
            Prepared::GeCuiRepulsion(t) => t.eval(agent),
            Prepared::BetaAgents(t) => t.eval(agent),
        }
    }
}

/// What one agent knows when it computes its control: its own state, the target, the obstacles and its
/// neighbours' states. The centralised engine points into the swarm's arrays; a vehicle running Shoal on
/// board lists the neighbours it has heard from.
pub struct Agent<'a, const D: usize> {
    pub q: Vector<D>,
    pub p: Vector<D>,
    pub target: Vector<D>,
    obstacles: &'a [Obstacle<D>],
    obstacle_ids: &'a [u32],
    positions: &'a [Vector<D>],
    velocities: &'a [Vector<D>],
    ids: Option<&'a [u32]>,
    /// The agent's index in the swarm and the swarm's shared pair parts, in the centralised form.
    index: usize,
    shared: Option<formation::SharedPairs<'a, D>>,
}

impl<'a, const D: usize> Agent<'a, D> {
    /// The obstacles that may act on this agent, as `(index, obstacle)` in increasing index order.
    #[inline]
    pub fn obstacles(&self) -> impl Iterator<Item = (usize, &'a Obstacle<D>)> + '_ {
        let all = self.obstacles;
        self.obstacle_ids
            .iter()
            .map(move |&k| (k as usize, &all[k as usize]))
    }

    /// States of the neighbours, as `(q_j, p_j)`.
    #[inline]
    pub fn neighbours(&self) -> impl Iterator<Item = (Vector<D>, Vector<D>)> + '_ {
        let count = self.ids.map_or(self.positions.len(), <[u32]>::len);
        (0..count).map(move |k| {
            let j = self.ids.map_or(k, |ids| ids[k] as usize);
            (self.positions[j], self.velocities[j])
        })
    }
}

/// Buffers a centralised control evaluation reuses from step to step: the formation's pair parts.
#[derive(Clone, Debug, Default)]
pub struct Scratch<const D: usize> {
    upper: Vec<PairPart<D>>,
}

/// A validated control law with the world it acts in (target and obstacles).
#[derive(Clone, Debug)]
pub struct Controller<const D: usize> {
    terms: Vec<Term>,
    prepared: Vec<Prepared>,
    target: Vector<D>,
    obstacles: Vec<Obstacle<D>>,
    index: ObstacleIndex,
    interaction_range: f64,
    /// Whether any obstacle moves (then [`Controller::set_time`] moves them).
    moving: bool,
}

impl<const D: usize> Controller<D> {
    /// Validates every term; error keys read `terms[k].name`.
    pub fn new(terms: Vec<Term>, target: Vector<D>, obstacles: Vec<Obstacle<D>>) -> Result<Self> {
        if !target.is_finite() {
            return Err(Error::invalid(
                "target.position",
                format!("{:?}", target.0),
                "must be finite",
            ));
        }
        let prepared = terms
            .iter()
            .enumerate()
            .map(|(k, t)| t.prepare(&format!("terms[{k}]"), &obstacles))
            .collect::<Result<Vec<_>>>()?;
        let interaction_range = terms
            .iter()
            .filter_map(|t| match t {
                Term::Formation(f) => Some(f.r),
                _ => None,
            })
            .fold(0.0, f64::max);
        let reach: Vec<Option<f64>> = obstacles
            .iter()
            .enumerate()
            .map(|(k, o)| {
                prepared
                    .iter()
                    .map(|t| t.reach(k, o))
                    .try_fold(0.0, |acc: f64, r| r.map(|r| acc.max(r)))
            })
            .collect();
        let index = ObstacleIndex::new(&obstacles, &reach);
        Ok(Controller {
            terms,
            prepared,
            target,
            moving: obstacles.iter().any(Obstacle::moves),
            obstacles,
            index,
            interaction_range,
        })
    }

    pub fn terms(&self) -> &[Term] {
        &self.terms
    }

    pub fn target(&self) -> Vector<D> {
        self.target
    }

    pub fn obstacles(&self) -> &[Obstacle<D>] {
        &self.obstacles
    }

    /// Whether any obstacle moves.
    pub fn has_moving_obstacles(&self) -> bool {
        self.moving
    }

    /// Puts every moving obstacle where it is at time t (s); the index treats them as candidates
    /// everywhere, so it stays valid.
    pub fn set_time(&mut self, t: f64) {
        if self.moving {
            for o in &mut self.obstacles {
                o.set_time(t);
            }
        }
    }

    /// Indices of the obstacles that may act at `q` (all of them when there are few), increasing.
    #[inline]
    pub fn nearby_obstacles(&self, q: Vector<D>) -> &[u32] {
        self.index.candidates(q)
    }

    /// Largest formation range r (m): the neighbour search radius; 0 without a formation term.
    pub fn interaction_range(&self) -> f64 {
        self.interaction_range
    }

    fn agent<'a>(
        &'a self,
        q: Vector<D>,
        p: Vector<D>,
        positions: &'a [Vector<D>],
        velocities: &'a [Vector<D>],
        ids: Option<&'a [u32]>,
    ) -> Agent<'a, D> {
        Agent {
            q,
            p,
            target: self.target,
            obstacles: &self.obstacles,
            obstacle_ids: self.index.candidates(q),
            positions,
            velocities,
            ids,
            index: 0,
            shared: None,
        }
    }

    /// Decentralised form: the control of one vehicle from its own state and the states of the neighbours
    /// it knows (any order; those beyond range r are ignored). Equal to the centralised result when the
    /// neighbours are listed in increasing index order.
    pub fn control_one(
        &self,
        q: Vector<D>,
        p: Vector<D>,
        neighbour_q: &[Vector<D>],
        neighbour_p: &[Vector<D>],
    ) -> Vector<D> {
        let agent = self.agent(q, p, neighbour_q, neighbour_p, None);
        self.sum_terms(&agent)
    }

    /// As [`Controller::control_one`], with `goal` (m) in place of the target (an escape's sub-goal).
    pub fn control_one_toward(
        &self,
        q: Vector<D>,
        p: Vector<D>,
        goal: Vector<D>,
        neighbour_q: &[Vector<D>],
        neighbour_p: &[Vector<D>],
    ) -> Vector<D> {
        let mut agent = self.agent(q, p, neighbour_q, neighbour_p, None);
        agent.target = goal;
        self.sum_terms(&agent)
    }

    #[inline]
    fn sum_terms(&self, agent: &Agent<'_, D>) -> Vector<D> {
        let mut u = Vector::ZERO;
        for term in &self.prepared {
            u += term.eval(agent);
        }
        u
    }

    /// Centralised form: `u` (N) for the swarm state `q`, `p` (N), with `neighbours` built for this `q`.
    pub fn control(
        &self,
        q: &[Vector<D>],
        p: &[Vector<D>],
        neighbours: &Neighbours,
        scratch: &mut Scratch<D>,
        u: &mut [Vector<D>],
    ) {
        if let Some(f) = self.shared_formation() {
            f.upper_pair_parts(q, neighbours, &mut scratch.upper);
        }
        self.control_with_pair_parts(q, p, neighbours, scratch, None, u);
    }

    /// The formation term whose pair parts a swarm shares (computed once per unordered pair, same
    /// bits), when there is exactly one.
    fn shared_formation(&self) -> Option<&formation::PreparedFormation> {
        let mut formations = self.prepared.iter().filter_map(|t| match t {
            Prepared::Formation(f) => Some(f),
            _ => None,
        });
        match (formations.next(), formations.next()) {
            (Some(f), None) => Some(f),
            _ => None,
        }
    }

    /// Finds the neighbours within the interaction range with `search` and, when the pair parts are
    /// shared, computes them in the same pass into `scratch`, for [`Self::control_with_pair_parts`].
    pub(crate) fn search_neighbours(
        &self,
        search: &mut VerletLists<D>,
        q: &[Vector<D>],
        range: f64,
        neighbours: &mut Neighbours,
        scratch: &mut Scratch<D>,
    ) {
        match self.shared_formation() {
            Some(f) => {
                search.update_with(q, range, neighbours, &mut scratch.upper, |i, ids, room| {
                    f.upper_pair_parts_of(q, i, ids, room)
                })
            }
            None => search.update(q, range, neighbours),
        }
    }

    /// As [`Self::control`], with the shared pair parts already in `scratch` for `neighbours`, and each
    /// agent's own goal `goals[i]` (m) in place of the target for the terms that pull toward it (an
    /// escape's sub-goal); `None`: the target for every agent.
    pub(crate) fn control_with_pair_parts(
        &self,
        q: &[Vector<D>],
        p: &[Vector<D>],
        neighbours: &Neighbours,
        scratch: &Scratch<D>,
        goals: Option<&[Vector<D>]>,
        u: &mut [Vector<D>],
    ) {
        let shared = self.shared_formation().map(|_| &scratch.upper[..]);
        let one = |(i, ui): (usize, &mut Vector<D>)| {
            let mut agent = self.agent(q[i], p[i], q, p, Some(neighbours.of(i)));
            agent.index = i;
            agent.shared = shared.map(|upper| formation::SharedPairs { neighbours, upper });
            if let Some(goals) = goals {
                agent.target = goals[i];
            }
            *ui = self.sum_terms(&agent);
        };
        if q.len() >= PARALLEL_MIN_AGENTS {
            u.par_iter_mut().enumerate().with_min_len(64).for_each(one);
        } else {
            u.iter_mut().enumerate().for_each(one);
        }
    }

    /// Each term's contribution apart: `out[k][i]` for term k and agent i. Their sum in term order is `u`.
    pub fn control_by_term(
        &self,
        q: &[Vector<D>],
        p: &[Vector<D>],
        neighbours: &Neighbours,
    ) -> Vec<Vec<Vector<D>>> {
        self.prepared
            .iter()
            .map(|term| {
                (0..q.len())
                    .map(|i| term.eval(&self.agent(q[i], p[i], q, p, Some(neighbours.of(i)))))
                    .collect()
            })
            .collect()
    }
}

pub(crate) fn check_positive(key: &str, name: &str, value: f64) -> Result<()> {
    crate::error::positive(&format!("{key}.{name}"), value, "").map(|_| ())
}

pub(crate) fn check_range(key: &str, name: &str, value: f64, lo: f64, hi: f64) -> Result<()> {
    if value.is_finite() && value >= lo && value <= hi {
        Ok(())
    } else {
        let range = if hi.is_infinite() {
            format!("≥ {lo}")
        } else {
            format!("in [{lo}, {hi}]")
        };
        Err(Error::invalid(
            format!("{key}.{name}"),
            value,
            format!("must be a finite number {range}"),
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every bounded obstacle term, so the index is on.
    fn obstacle_terms() -> Vec<Term> {
        serde_json::from_str(
            r#"[{"type": "exponential_repulsion", "lambda": 50, "alpha_o": 1, "gamma": 2, "n": 2},
                {"type": "velocity_repulsion", "k_v": 4, "gamma": 2, "n": 2},
                {"type": "khatib_repulsion", "eta": 10, "rho0": 12},
                {"type": "beta_agents", "c1_beta": 5, "c2_beta": 1, "d_prime": 4.2, "r_prime": 5.04}]"#,
        )
        .unwrap()
    }

    /// At 2000 points over [0, 800] × [0, height] m outside every obstacle, the control with the index's
    /// candidates equals the control over every obstacle, bit for bit. Returns how many obstacle visits
    /// the index saved.
    fn index_changes_no_bit(c: &Controller<2>, height: f64) -> usize {
        let all: Vec<u32> = (0..c.obstacles.len() as u32).collect();
        let mut skipped = 0;
        for i in 0..2000 {
            let q = Vector([(i as f64 * 0.3871) % 800.0, (i as f64 * 0.7919) % height]);
            let p = Vector([1.0, -0.5]);
            if c.obstacles.iter().any(|o| o.clearance(q) <= 0.0) {
                continue;
            }
            skipped += all.len() - c.nearby_obstacles(q).len();
            let mut everything = c.agent(q, p, &[], &[], None);
            everything.obstacle_ids = &all;
            assert_eq!(
                c.sum_terms(&c.agent(q, p, &[], &[], None)),
                c.sum_terms(&everything)
            );
        }
        skipped
    }

    /// With many obstacles the index skips those out of reach; the sums must keep the same bits.
    #[test]
    fn obstacle_index_changes_no_bit() {
        let obstacles: Vec<Obstacle<2>> = (0..400)
            .map(|k| {
                Obstacle::disc(
                    Vector([(k % 20) as f64 * 40.0, (k / 20) as f64 * 40.0]),
                    2.0 + (k % 3) as f64,
                )
            })
            .collect();
        let c = Controller::new(obstacle_terms(), Vector([0.0, 0.0]), obstacles).unwrap();
        let skipped = index_changes_no_bit(&c, 800.0);
        assert!(
            skipped > 1000 * 390,
            "the index should skip most obstacles ({skipped})"
        );
    }

    /// The same with every 2-D shape, a long wall that spans many cells, and moving obstacles.
    #[test]
    fn obstacle_index_changes_no_bit_for_any_shape() {
        let specs: Vec<String> = (0..200)
            .map(|k| {
                let (x, y) = ((k % 20) as f64 * 40.0, (k / 20) as f64 * 40.0);
                match k % 5 {
                    0 => format!(r#"{{"type": "disc", "centre": [{x}, {y}], "radius": 3}}"#),
                    1 => format!(
                        r#"{{"type": "box", "min": [{x}, {y}], "max": [{}, {}]}}"#,
                        x + 6.0,
                        y + 2.0
                    ),
                    2 => format!(
                        r#"{{"type": "polygon", "vertices": [[{x}, {y}], [{}, {y}], [{x}, {}]], "scale": 3}}"#,
                        x + 8.0,
                        y + 5.0
                    ),
                    3 => format!(
                        r#"{{"type": "wall", "points": [[{x}, {y}], [{}, {}], [{}, {y}]], "thickness": 1}}"#,
                        x + 5.0,
                        y + 5.0,
                        x + 10.0
                    ),
                    _ => format!(
                        r#"{{"type": "disc", "centre": [{x}, {y}], "radius": 2, "velocity": [1.5, -0.5]}}"#
                    ),
                }
            })
            .chain([r#"{"type": "wall", "points": [[-5, -5], [800, 400]], "thickness": 2}"#.into()])
            .collect();
        let specs: Vec<crate::obstacles::ObstacleSpec> =
            serde_json::from_str(&format!("[{}]", specs.join(","))).unwrap();
        let obstacles = crate::obstacles::compile_obstacles::<2>(&specs).unwrap();
        let mut c = Controller::new(obstacle_terms(), Vector([0.0, 0.0]), obstacles).unwrap();
        let mut skipped = 0;
        for t in [0.0, 7.5] {
            c.set_time(t);
            skipped += index_changes_no_bit(&c, 400.0);
        }
        assert!(
            skipped > 2 * 1000 * 150,
            "the index should skip most obstacles ({skipped})"
        );
    }
}
