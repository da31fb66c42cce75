//! The step as a fixed pipeline of named stages (docs/architecture.md draws it and tables what each
//! stage reads and writes).
//!
//! A step takes the swarm from a state at which every AUV has decided (its command u_k is known) to the
//! next such state, in two halves:
//!
//! - **advance**: actuate → integrate → pose → guard the state → sense → guard the senses → measure;
//! - **decide**: guide → control → filter → escape → guard the controls.
//!
//! [`crate::Simulation::step`] runs advance then decide, so each recorded state carries the command it
//! decided; [`crate::Simulation::step_with_controls`] runs decide with a policy's commands in place of
//! the law's, then advance. Every stage is a module with one function, `run`, of the same signature
//! ([`Stage`]); it reads what the stages before it wrote and writes its own part. An optional feature
//! (links, navigation, current, guidance, escape, filter) is a part of a stage: its own folder holds its
//! specification, its state, its report and the function the stage calls.

mod actuate;
mod control;
pub(crate) mod escape;
mod filter;
mod guard;
mod guide;
mod integrate;
mod measure;
mod pose;
mod sense;

pub use control::decide_swarm;
pub use filter::decide_one;
pub use sense::Percepts;

use crate::acoustic::Heard;
use crate::control::Scratch;
use crate::metrics::Metrics;
use crate::neighbors::{Crowding, Neighbours, VerletLists};
use crate::safety::Intervention;
use crate::state::State;
use crate::vector::Vector;
use crate::world::World;

/// A stage of the step: it reads the world and the stages before it, and writes its part of the state,
/// of the step's working data and of the measures.
pub type Stage<const D: usize> = fn(&World<D>, &mut State<D>, &mut Work<D>, &mut Metrics);

/// From a decided state to the next state, sensed and measured.
pub fn advance<const D: usize>() -> [(&'static str, Stage<D>); 7] {
    [
        ("actuate", actuate::run),
        ("integrate", integrate::run),
        ("pose", pose::run),
        ("guard the state", guard::state),
        ("sense", sense::run),
        ("guard the senses", guard::senses),
        ("measure", measure::run),
    ]
}

/// Every AUV's command at the state sensed.
pub fn decide<const D: usize>() -> [(&'static str, Stage<D>); 5] {
    [
        ("guide", guide::run),
        ("control", control::run),
        ("filter", filter::run),
        ("escape", escape::run),
        ("guard the controls", guard::controls),
    ]
}

/// The first state of a run: guarded, sensed and measured as after a step.
pub fn start<const D: usize>() -> [(&'static str, Stage<D>); 4] {
    [
        ("guard the state", guard::state),
        ("sense", sense::run),
        ("guard the senses", guard::senses),
        ("measure", measure::run),
    ]
}

/// Runs `stages` in order, stopping at the numeric guard; whether the state is still sound.
pub fn run<const D: usize>(
    stages: &[(&'static str, Stage<D>)],
    world: &World<D>,
    state: &mut State<D>,
    work: &mut Work<D>,
    metrics: &mut Metrics,
) -> bool {
    for (_, stage) in stages {
        if state.divergence.is_some() {
            return false;
        }
        stage(world, state, work, metrics);
    }
    state.divergence.is_none()
}

/// What the stages of a step hand on to each other, kept from step to step for its buffers.
#[derive(Clone, Default)]
pub struct Work<const D: usize> {
    /// Neighbour lists of the true positions: the measures', and the law's when every AUV knows the
    /// truth.
    pub(crate) search: VerletLists<D>,
    pub(crate) neighbours: Neighbours,
    /// With drifting navigation and no acoustic links: the lists of the estimated positions, which the
    /// law reads.
    pub(crate) believed_search: VerletLists<D>,
    pub(crate) believed: Neighbours,
    /// The formation term's value of every agent for the lists the law reads, and whether the search
    /// computed them.
    pub(crate) shared: Scratch<D>,
    pub(crate) shares_formation: bool,
    /// With acoustic links: what each AUV has heard.
    pub(crate) heard: Heard<D>,
    /// The current's drift c(q_k) (m/s) at the start of a step; empty in still water.
    pub(crate) drift: Vec<Vector<D>>,
    /// The positions (m) the last step started from, for the measures of the motion over it.
    pub(crate) previous: Vec<Vector<D>>,
    /// The accelerations the vehicles carry out where they differ from the commands (a heading bias
    /// turns them); empty otherwise.
    pub(crate) actuated: Vec<Vector<D>>,
    /// What the safety filter did to each AUV's command at the current state.
    pub(crate) interventions: Vec<Intervention>,
    /// The velocities (m/s) the filter reckons with where they are not p (a REMUS's: where it is going,
    /// and its guidance's reference, which the commands act on).
    pub(crate) filter_velocities: (Vec<Vector<D>>, Vec<Vector<D>>),
    /// Whether the commands of the current state are given from outside (a policy's) instead of the
    /// law's.
    pub(crate) given: bool,
    /// Whether the measure stage leaves the run's measures alone ([`crate::Simulation::skip_measures`]).
    pub(crate) unmeasured: bool,
}

impl<const D: usize> Work<D> {
    /// The working data of a swarm of `n` AUVs.
    pub fn new(n: usize) -> Self {
        Work {
            interventions: vec![Intervention::None; n],
            ..Work::default()
        }
    }

    /// The neighbour lists of the true positions at the current state.
    pub fn neighbours(&self) -> &Neighbours {
        &self.neighbours
    }

    /// What the safety filter did to each AUV's command at the current state.
    pub fn interventions(&self) -> &[Intervention] {
        &self.interventions
    }

    /// How many times the neighbour candidates were searched anew (the other steps only filtered them).
    pub fn neighbour_rebuilds(&self) -> u64 {
        self.search.rebuilds()
    }

    /// The crowd one of the state's neighbour searches met (true positions, estimated ones, the
    /// acoustic links'), if one did: its lists were then left empty.
    pub fn crowding<'a>(&'a self, s: &'a State<D>) -> Option<&'a Crowding> {
        self.search
            .crowded()
            .or_else(|| self.believed_search.crowded())
            .or_else(|| s.links.as_ref().and_then(|l| l.crowded()))
    }
}
