//! The control law as data: `u_i = Σ_terms term(i)`, each term a value of [`Term`], evaluated in list order.
//!
//! Every term reads what one agent knows ([`Agent`]: its own state, its goal, the obstacles near it and
//! its neighbours), so the terms of all agents can be computed in any order (and in parallel) before any
//! agent moves; each agent's sum runs in a fixed order, so the result is the same for any thread count.
//! A term is a specification ([`TermSpec`]) and a compiled form ([`CompiledTerm`]) in a file of its own,
//! registered once below. The law knows nothing of where the obstacles are indexed or what filters its
//! output: the step's control stage asks it for one agent's u at a time.

mod beta;
mod formation;
mod orca;
mod repulsion;
mod target;
mod term;
mod vasarhelyi;

pub use beta::{BetaAgents, CompiledBeta};
pub use formation::{CompiledFormation, Formation};
pub use orca::Orca;
pub use repulsion::{
    CompiledExponentialRepulsion, CompiledVelocityRepulsion, ExponentialRepulsion, GeCuiRepulsion,
    KhatibRepulsion, PaperLiteralRepulsion, VelocityRepulsion,
};
pub use target::{
    ClassicAttraction, CompiledAttraction, Damping, ExponentialAttraction, GammaAgent,
};
pub use term::{CompiledTerm, TermSpec};
pub use vasarhelyi::{braking, CompiledVasarhelyi, Vasarhelyi};

use crate::current::Current;
use crate::error::{Error, Result};
use crate::neighbors::{Neighbours, VerletLists};
use crate::obstacles::{Obstacle, ObstacleModel};
use crate::parallel;
use crate::vector::Vector;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// Declares the terms of the control law: the tagged enum of their specifications ([`Term`], as written
/// in a world description: `{"type": "<name>", ...}`) and of their compiled forms, with the dispatch
/// from one to the other.
macro_rules! register_terms {
    ($($variant:ident($spec:ty) = $name:literal,)+) => {
        /// One term of the control law. In a world description: `{"type": "formation", "c1_alpha": ..., ...}`.
        #[derive(Clone, Debug, Deserialize, JsonSchema, Serialize, PartialEq)]
        #[serde(tag = "type")]
        pub enum Term {
            $(#[serde(rename = $name)] $variant($spec),)+
        }

        /// A term with its derived constants computed once.
        #[derive(Clone, Debug)]
        enum Compiled {
            $($variant(<$spec as TermSpec>::Compiled),)+
        }

        impl Term {
            /// The term's name as written in a world description.
            pub fn name(&self) -> &'static str {
                match self {
                    $(Term::$variant(_) => $name,)+
                }
            }

            /// The range (m) within which other agents act through this term (0: none).
            pub fn interaction_range(&self) -> f64 {
                match self {
                    $(Term::$variant(t) => t.interaction_range(),)+
                }
            }

            fn compile<const D: usize>(&self, key: &str, obstacles: &[ObstacleModel<D>]) -> Result<Compiled> {
                match self {
                    $(Term::$variant(t) => {
                        t.validate(key)?;
                        Ok(Compiled::$variant(t.compile(obstacles)))
                    })+
                }
            }
        }

        impl Compiled {
            fn reach<const D: usize>(&self, k: usize, obstacle: &ObstacleModel<D>) -> Option<f64> {
                match self {
                    $(Compiled::$variant(t) => t.reach(k, obstacle),)+
                }
            }

            #[inline]
            fn eval<const D: usize>(&self, agent: &Agent<'_, D>) -> Vector<D> {
                match self {
                    $(Compiled::$variant(t) => t.eval(agent),)+
                }
            }
        }
    };
}

register_terms! {
    Formation(Formation) = "formation",
    ExponentialAttraction(ExponentialAttraction) = "exponential_attraction",
    ClassicAttraction(ClassicAttraction) = "classic_attraction",
    GammaAgent(GammaAgent) = "gamma_agent",
    Damping(Damping) = "damping",
    ExponentialRepulsion(ExponentialRepulsion) = "exponential_repulsion",
    VelocityRepulsion(VelocityRepulsion) = "velocity_repulsion",
    KhatibRepulsion(KhatibRepulsion) = "khatib_repulsion",
    PaperLiteralRepulsion(PaperLiteralRepulsion) = "paper_literal_repulsion",
    GeCuiRepulsion(GeCuiRepulsion) = "ge_cui_repulsion",
    BetaAgents(BetaAgents) = "beta_agents",
    Orca(Orca) = "orca",
    Vasarhelyi(Vasarhelyi) = "vasarhelyi",
}

/// What one agent knows when it computes its control: its own state, its goal, the obstacles where they
/// are and its neighbours' states. The centralised engine points into the swarm's arrays; a vehicle
/// running Shoal on board lists the neighbours it has heard from.
pub struct Agent<'a, const D: usize> {
    pub q: Vector<D>,
    pub p: Vector<D>,
    /// Where the terms that pull toward the target pull (m): the target, an AUV's own goal, or a
    /// sub-goal (an escape's, the guidance's).
    pub target: Vector<D>,
    /// The radius (m) of the region around `target` the pull stops at: the target's settling radius
    /// when `target` is the target, else 0.
    pub settle_radius: f64,
    obstacles: &'a [Obstacle<D>],
    obstacle_ids: &'a [u32],
    positions: &'a [Vector<D>],
    velocities: &'a [Vector<D>],
    ids: Option<&'a [u32]>,
    /// The agent's index in the swarm and, in the centralised form, the formation term's value of
    /// every agent when the swarm's search computed them.
    index: usize,
    shared: Option<&'a [Vector<D>]>,
    /// The water's current and the time (s), for the terms that reckon over the ground (ORCA); None:
    /// still water.
    water: Option<(&'a Current<D>, f64)>,
}

/// Whom an agent knows, and how.
#[derive(Clone, Copy)]
pub enum Neighbourhood<'a, const D: usize> {
    /// Agent `index` of a swarm at positions `q` and velocities `p`: its neighbours are its entry in
    /// `lists`, and `shared` holds the formation term's value of every agent (see
    /// [`Law::search_neighbours`]) when the search computed them.
    Swarm {
        index: usize,
        q: &'a [Vector<D>],
        p: &'a [Vector<D>],
        lists: &'a Neighbours,
        shared: Option<&'a [Vector<D>]>,
    },
    /// The states of the neighbours it has heard of, as positions and velocities, any order.
    Listed {
        q: &'a [Vector<D>],
        p: &'a [Vector<D>],
    },
}

impl<'a, const D: usize> Agent<'a, D> {
    /// The offset (m) from the agent to the nearest point of the region it is pulled to: toward
    /// `target`, short of it by the settling radius, zero inside.
    #[inline]
    pub fn to_goal(&self) -> Vector<D> {
        let to = self.target - self.q;
        if self.settle_radius == 0.0 {
            return to;
        }
        let d = to.norm();
        if d <= self.settle_radius {
            Vector::ZERO
        } else {
            to * (1.0 - self.settle_radius / d)
        }
    }

    /// Pulls the agent toward `goal` (m) instead: the target keeps its settling region, any other
    /// point (an AUV's own goal, an escape's sub-goal) has none.
    #[inline]
    pub fn aim(&mut self, goal: Vector<D>) {
        if goal != self.target {
            self.settle_radius = 0.0;
        }
        self.target = goal;
    }

    /// In the current `current` at time `t` (s): the terms that reckon over the ground add it.
    #[inline]
    pub fn in_water(mut self, current: Option<&'a Current<D>>, t: f64) -> Self {
        self.water = current.map(|c| (c, t));
        self
    }

    /// The current (m/s) at `q` (m); zero in still water.
    #[inline]
    pub fn drift(&self, q: Vector<D>) -> Vector<D> {
        self.water
            .map_or(Vector::ZERO, |(current, t)| current.velocity(q, t))
    }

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

    /// An agent at `q`, `p` with every obstacle of `obstacles` and no neighbour, its target at the origin.
    #[cfg(test)]
    pub(crate) fn alone(q: Vector<D>, p: Vector<D>, obstacles: &'a [Obstacle<D>]) -> Self {
        const ALL: [u32; 64] = {
            let mut ids = [0u32; 64];
            let mut k = 0;
            while k < 64 {
                ids[k] = k as u32;
                k += 1;
            }
            ids
        };
        Agent {
            q,
            p,
            target: Vector::ZERO,
            settle_radius: 0.0,
            obstacles,
            obstacle_ids: &ALL[..obstacles.len()],
            positions: &[],
            velocities: &[],
            ids: None,
            index: 0,
            shared: None,
            water: None,
        }
    }
}

/// What a swarm's neighbour search computes for the law while each agent's list is in cache, kept from
/// step to step for its buffer: the formation term's value of every agent.
#[derive(Clone, Debug, Default)]
pub struct Scratch<const D: usize> {
    formation: Vec<Vector<D>>,
    /// The formation's pair parts, one per storage slot of the lists (a small swarm's search).
    parts: Vec<formation::PairPart<D>>,
}

impl<const D: usize> Scratch<D> {
    /// u_i^α (m/s²) of every agent at the last search.
    pub fn formation(&self) -> &[Vector<D>] {
        &self.formation
    }
}

/// A validated control law with its target. It reads everything that changes (the agents' states, the
/// obstacles where they are) from its caller, so it never changes.
#[derive(Clone, Debug)]
pub struct Law<const D: usize> {
    terms: Vec<Term>,
    compiled: Vec<Compiled>,
    target: Vector<D>,
    settle_radius: f64,
    interaction_range: f64,
}

impl<const D: usize> Law<D> {
    /// Validates every term (error keys read `terms[k].name`) for the target (m) and the world's
    /// obstacles.
    pub fn new(
        terms: Vec<Term>,
        target: Vector<D>,
        obstacles: &[ObstacleModel<D>],
    ) -> Result<Self> {
        if !target.is_finite() {
            return Err(Error::invalid(
                "target.position",
                format!("{:?}", target.0),
                "must be finite",
            ));
        }
        let compiled = terms
            .iter()
            .enumerate()
            .map(|(k, t)| t.compile(&format!("terms[{k}]"), obstacles))
            .collect::<Result<Vec<_>>>()?;
        let interaction_range = terms
            .iter()
            .map(Term::interaction_range)
            .fold(0.0, f64::max);
        Ok(Law {
            terms,
            compiled,
            target,
            settle_radius: 0.0,
            interaction_range,
        })
    }

    pub fn terms(&self) -> &[Term] {
        &self.terms
    }

    pub fn target(&self) -> Vector<D> {
        self.target
    }

    /// The radius (m) of the region around the target its pull stops at (0: the point).
    pub fn settle_radius(&self) -> f64 {
        self.settle_radius
    }

    /// Largest interaction range (m) of the terms; 0 without a term that acts between agents.
    pub fn interaction_range(&self) -> f64 {
        self.interaction_range
    }

    /// With the pull toward the target stopping `radius` (m) from it (see [`Agent::to_goal`]).
    pub fn settling_at(mut self, radius: f64) -> Result<Self> {
        if !(radius.is_finite() && radius >= 0.0) {
            return Err(Error::invalid(
                "target.settle_radius",
                radius,
                "must be finite and ≥ 0 (m)",
            ));
        }
        self.settle_radius = radius;
        Ok(self)
    }

    /// The law with only its terms that act on obstacles (the repulsions and β-agents), for a
    /// formation that takes the place of the α-lattice and the target terms; ORCA and Vásárhelyi's law,
    /// which decide the whole velocity, are refused.
    pub fn obstacle_terms(&self) -> Result<Self> {
        let keep = |t: &Term| {
            !matches!(
                t,
                Term::Formation(_)
                    | Term::ExponentialAttraction(_)
                    | Term::ClassicAttraction(_)
                    | Term::GammaAgent(_)
                    | Term::Damping(_)
            )
        };
        if let Some(t) = self
            .terms
            .iter()
            .find(|t| matches!(t, Term::Orca(_) | Term::Vasarhelyi(_)))
        {
            return Err(Error::invalid(
                "formation",
                "on",
                format!(
                    "flies its own law beside the obstacle terms: it does not take {} (terms: {})",
                    if matches!(t, Term::Orca(_)) {
                        "ORCA"
                    } else {
                        "Vásárhelyi's law"
                    },
                    t.name()
                ),
            ));
        }
        let (terms, compiled) = self
            .terms
            .iter()
            .zip(&self.compiled)
            .filter(|(t, _)| keep(t))
            .map(|(t, c)| (t.clone(), c.clone()))
            .unzip();
        Ok(Law {
            terms,
            compiled,
            target: self.target,
            settle_radius: 0.0,
            interaction_range: 0.0,
        })
    }

    /// Up to which ρ (m), at least `least`, any term acts near obstacle k (for a disc, the distance
    /// from its centre); None if some term's reach is unbounded.
    pub fn reach(&self, k: usize, obstacle: &ObstacleModel<D>, least: f64) -> Option<f64> {
        self.compiled
            .iter()
            .map(|t| t.reach(k, obstacle))
            .try_fold(least, |acc: f64, r| r.map(|r| acc.max(r)))
    }

    /// The agent at `q`, `p` (m, m/s) pulled toward `goal` (m: the target keeps its settling region, any
    /// other point has none), among `obstacles` of which those listed in `obstacle_ids` (increasing) may
    /// act on it, knowing its neighbours as `known`.
    #[inline(always)]
    pub fn agent<'a>(
        &self,
        q: Vector<D>,
        p: Vector<D>,
        goal: Vector<D>,
        obstacles: &'a [Obstacle<D>],
        obstacle_ids: &'a [u32],
        known: Neighbourhood<'a, D>,
    ) -> Agent<'a, D> {
        let (positions, velocities, ids, index, shared) = match known {
            Neighbourhood::Swarm {
                index,
                q,
                p,
                lists,
                shared,
            } => (q, p, Some(lists.of(index)), index, shared),
            Neighbourhood::Listed { q, p } => (q, p, None, 0, None),
        };
        let mut agent = Agent {
            q,
            p,
            target: self.target,
            settle_radius: self.settle_radius,
            obstacles,
            obstacle_ids,
            positions,
            velocities,
            ids,
            index,
            shared,
            water: None,
        };
        agent.aim(goal);
        agent
    }

    /// The law's control u (m/s²) of one agent: its terms summed in order.
    #[inline]
    pub fn eval(&self, agent: &Agent<'_, D>) -> Vector<D> {
        let mut u = Vector::ZERO;
        for term in &self.compiled {
            u += term.eval(agent);
        }
        u
    }

    /// The command (m/s²) without the formation term: the law of an AUV that has come to its own goal's
    /// region, where the goals, not the lattice, say where it stays (docs/planning.md, "Goals of their
    /// own").
    pub fn eval_without_formation(&self, agent: &Agent<'_, D>) -> Vector<D> {
        let mut u = Vector::ZERO;
        for term in &self.compiled {
            if !matches!(term, Compiled::Formation(_)) {
                u += term.eval(agent);
            }
        }
        u
    }

    /// The formation term whose values a swarm's search computes (the same bits as its own
    /// evaluation), when there is exactly one.
    fn shared_formation(&self) -> Option<&CompiledFormation> {
        let mut formations = self.compiled.iter().filter_map(|t| match t {
            Compiled::Formation(f) => Some(f),
            _ => None,
        });
        match (formations.next(), formations.next()) {
            (Some(f), None) => Some(f),
            _ => None,
        }
    }

    /// Finds the neighbours within `range` (m) of a swarm at positions `q` (m) and velocities `p`
    /// (m/s) with `search` and, when the law has one formation term, computes its value for every
    /// agent in the same pass (while the agent's list is in cache) into `scratch`; returns whether it
    /// did (then [`Neighbourhood::Swarm`] may carry [`Scratch::formation`]).
    pub fn search_neighbours(
        &self,
        search: &mut VerletLists<D>,
        q: &[Vector<D>],
        p: &[Vector<D>],
        range: f64,
        neighbours: &mut Neighbours,
        scratch: &mut Scratch<D>,
    ) -> bool {
        match self.shared_formation() {
            // A small swarm on one thread: each pair's part once, after the search.
            Some(f) if !parallel::is_parallel(q.len()) => {
                search.update(q, range, neighbours);
                f.values_pairwise(q, p, neighbours, &mut scratch.formation, &mut scratch.parts);
                true
            }
            Some(f) => {
                search.update_with(q, range, neighbours, &mut scratch.formation, |i, ids| {
                    f.value_of(q, p, i, ids)
                });
                true
            }
            None => {
                search.update(q, range, neighbours);
                false
            }
        }
    }

    /// Each term's contribution apart, for a swarm at `q`, `p` with `neighbours` built for this `q`, each
    /// agent among the obstacles `near(q_i)` lists, in the `current` (None: still water) at time `t`
    /// (s), which the terms that reckon over the ground add (the damping, ORCA), as the engine's step
    /// does: `out[k][i]` for term k and agent i. Their sum in term order is the law's u.
    #[allow(clippy::too_many_arguments)]
    pub fn control_by_term<'a>(
        &self,
        obstacles: &'a [Obstacle<D>],
        near: impl Fn(Vector<D>) -> &'a [u32],
        q: &[Vector<D>],
        p: &[Vector<D>],
        neighbours: &Neighbours,
        current: Option<&'a Current<D>>,
        t: f64,
    ) -> Vec<Vec<Vector<D>>> {
        self.compiled
            .iter()
            .map(|term| {
                (0..q.len())
                    .map(|i| {
                        let known = Neighbourhood::Swarm {
                            index: i,
                            q,
                            p,
                            lists: neighbours,
                            shared: None,
                        };
                        term.eval(
                            &self
                                .agent(q[i], p[i], self.target, obstacles, near(q[i]), known)
                                .in_water(current, t),
                        )
                    })
                    .collect()
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::obstacles::Obstacles;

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

    /// The law's obstacles indexed as a world indexes them (each to the reach of the terms).
    fn indexed(law: &Law<2>, models: Vec<ObstacleModel<2>>) -> Obstacles<2> {
        let reach: Vec<Option<f64>> = models
            .iter()
            .enumerate()
            .map(|(k, o)| law.reach(k, o, o.r_ref))
            .collect();
        Obstacles::new(models, &reach)
    }

    /// At 2000 points over [0, 800] × [0, height] m outside every obstacle, the control with the index's
    /// candidates equals the control over every obstacle, bit for bit. Returns how many obstacle visits
    /// the index saved.
    fn index_changes_no_bit(
        law: &Law<2>,
        set: &Obstacles<2>,
        obstacles: &[Obstacle<2>],
        height: f64,
    ) -> usize {
        let all: Vec<u32> = (0..obstacles.len() as u32).collect();
        let mut skipped = 0;
        let alone = Neighbourhood::Listed { q: &[], p: &[] };
        for i in 0..2000 {
            let q = Vector([(i as f64 * 0.3871) % 800.0, (i as f64 * 0.7919) % height]);
            let p = Vector([1.0, -0.5]);
            if obstacles.iter().any(|o| o.clearance(q) <= 0.0) {
                continue;
            }
            let near = set.near(q);
            skipped += all.len() - near.len();
            let target = law.target();
            assert_eq!(
                law.eval(&law.agent(q, p, target, obstacles, near, alone)),
                law.eval(&law.agent(q, p, target, obstacles, &all, alone))
            );
        }
        skipped
    }

    /// The formation term's values from a swarm's search, each pair's part once (a small swarm) or per
    /// agent in the search's pass (a large one), are each agent's own sum, bit for bit.
    #[test]
    fn formation_values_of_a_search_are_each_agents_own_sum() {
        let terms: Vec<Term> = serde_json::from_str(
            r#"[{"type": "formation", "c1_alpha": 0.5, "c2_alpha": 1.4, "epsilon": 0.1, "d": 7,
                 "r": 8.4, "h": 0.2, "a": 5, "b": 5}]"#,
        )
        .unwrap();
        let law = Law::new(terms, Vector([0.0, 0.0]), &[]).unwrap();
        for n in [12, 700] {
            // A jittered lattice at about the spacing, so that lists are long and change in length.
            let side = (n as f64).sqrt().ceil() as usize;
            let draw = |k: usize, axis: u64| crate::random::uniform(3, k as u64, axis, 0, 0) - 0.5;
            let q: Vec<Vector<2>> = (0..n)
                .map(|k| {
                    let (x, y) = ((k % side) as f64, (k / side) as f64);
                    Vector([6.5 * x + 3.0 * draw(k, 0), 6.5 * y + 3.0 * draw(k, 1)])
                })
                .collect();
            let p: Vec<Vector<2>> = (0..n).map(|k| Vector([draw(k, 2), draw(k, 3)])).collect();
            let (mut search, mut lists, mut scratch) = Default::default();
            assert!(law.search_neighbours(&mut search, &q, &p, 8.4, &mut lists, &mut scratch));
            let own = law.control_by_term(&[], |_| &[], &q, &p, &lists, None, 0.0);
            assert!(
                lists.pair_count() > 3 * n,
                "{n} AUVs: {} pairs",
                lists.pair_count()
            );
            assert_eq!(scratch.formation().len(), n);
            for (got, want) in scratch.formation().iter().zip(&own[0]) {
                assert_eq!(got.0.map(f64::to_bits), want.0.map(f64::to_bits));
            }
            // Lists three times as long (a safety filter's range): the neighbours beyond r change no bit.
            let (mut search, mut long, mut wide) = Default::default();
            assert!(law.search_neighbours(&mut search, &q, &p, 24.3, &mut long, &mut wide));
            assert!(long.pair_count() > 5 * lists.pair_count() / 2);
            for (got, want) in wide.formation().iter().zip(scratch.formation()) {
                assert_eq!(got.0.map(f64::to_bits), want.0.map(f64::to_bits));
            }
        }
    }

    /// With many obstacles the index skips those out of reach; the sums must keep the same bits.
    #[test]
    fn obstacle_index_changes_no_bit() {
        let obstacles: Vec<ObstacleModel<2>> = (0..400)
            .map(|k| {
                ObstacleModel::disc(
                    Vector([(k % 20) as f64 * 40.0, (k / 20) as f64 * 40.0]),
                    2.0 + (k % 3) as f64,
                )
            })
            .collect();
        let law = Law::new(obstacle_terms(), Vector([0.0, 0.0]), &obstacles).unwrap();
        let set = indexed(&law, obstacles);
        let skipped = index_changes_no_bit(&law, &set, &set.at(0.0), 800.0);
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
        let law = Law::new(obstacle_terms(), Vector([0.0, 0.0]), &obstacles).unwrap();
        let set = indexed(&law, obstacles);
        let mut skipped = 0;
        for t in [0.0, 7.5] {
            skipped += index_changes_no_bit(&law, &set, &set.at(t), 400.0);
        }
        assert!(
            skipped > 2 * 1000 * 150,
            "the index should skip most obstacles ({skipped})"
        );
    }
}
