//! A running simulation: the world, the state, the working data of its steps and the measures so far,
//! advanced by the step's pipeline of stages (see [`crate::step`]). Every entry point ([`Simulation::advance`],
//! [`Simulation::step`], [`Simulation::step_with_controls`], and through it the batched environments) runs
//! the same stages, the numeric guard and the measures included.

use crate::error::{Error, Result};
use crate::guard::Divergence;
use crate::metrics::Metrics;
use crate::neighbors::{Crowding, Neighbours};
use crate::parallel;
use crate::planning::PlanReport;
use crate::safety::Intervention;
use crate::sink::{Frame, FrameSink};
use crate::state::State;
use crate::step::{self, Work};
use crate::vector::Vector;
use crate::world::World;
use serde::Serialize;

/// What a run reports: its measures and, when the world has them, what its navigation, stall detection,
/// guidance and acoustic links did.
#[derive(Clone, Debug, Serialize)]
pub struct RunReport {
    #[serde(flatten)]
    pub measures: crate::metrics::Report,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub navigation: Option<crate::navigation::Report>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub escape: Option<crate::escape::Report>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub guidance: Option<PlanReport>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub acoustic: Option<crate::acoustic::Report>,
    pub stall: crate::stall::Report,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub formation: Option<crate::formation::Report>,
}

/// A running simulation: the world, the state, the working data its steps reuse, and the measures.
pub struct Simulation<const D: usize> {
    world: World<D>,
    state: State<D>,
    work: Work<D>,
    metrics: Metrics,
    lattice_spacing: Option<f64>,
    /// Whether the current state's commands are the law's decision at it (after a start or a
    /// [`Simulation::step`]), not a policy's applied at the state before.
    decided: bool,
}

/// What the law decides at a state, with everything its decision changed (the guidance's goals, the
/// escape's memory, the filter's measures): [`Simulation::law_decision`] makes one without changing
/// the simulation, [`Simulation::step_decided`] carries it out.
pub struct Decision<const D: usize> {
    state: State<D>,
    work: Work<D>,
    metrics: Metrics,
    step: u64,
}

impl<const D: usize> Decision<D> {
    /// The law's command for each AUV (m/s²), after the filter and the escape.
    pub fn commands(&self) -> &[Vector<D>] {
        &self.state.u
    }
}

impl<const D: usize> Simulation<D> {
    /// Starts from positions `q` (m) and velocities `p` (m/s), flat (N·D,) row-major.
    pub fn new(world: World<D>, q: &[f64], p: &[f64]) -> Result<Self> {
        let state = State::start(&world, q, p)?;
        let n = state.q.len();
        let lattice_spacing = world.law.terms().iter().find_map(|t| match t {
            crate::control::Term::Formation(f) => Some(f.d),
            _ => None,
        });
        let mut sim = Simulation {
            world,
            state,
            work: Work::new(n),
            metrics: Metrics::new(n),
            lattice_spacing,
            decided: false,
        };
        sim.begin();
        Ok(sim)
    }

    /// Starts again from `q`, `p` (as [`Simulation::new`]) in the same world, reusing the buffers.
    pub fn restart(&mut self, q: &[f64], p: &[f64]) -> Result<()> {
        self.state = State::start(&self.world, q, p)?;
        let n = self.state.q.len();
        self.work.interventions = vec![Intervention::None; n];
        self.metrics = Metrics::new(n);
        self.begin();
        Ok(())
    }

    /// The first state sensed, measured and decided.
    fn begin(&mut self) {
        self.metrics.frame_next = true; // the first state is recorded
        let _ = self.run(&step::start()) && self.run(&step::decide());
        self.metrics.frame_next = false;
        self.decided = true;
    }

    /// Runs `stages` on this simulation; whether the state is still sound.
    fn run(&mut self, stages: &[(&'static str, step::Stage<D>)]) -> bool {
        let (w, s, x, m) = (
            &self.world,
            &mut self.state,
            &mut self.work,
            &mut self.metrics,
        );
        step::run(stages, w, s, x, m)
    }

    pub fn world(&self) -> &World<D> {
        &self.world
    }

    pub fn state(&self) -> &State<D> {
        &self.state
    }

    pub fn step_count(&self) -> u64 {
        self.state.step
    }

    /// Current time (s): step count × dt.
    pub fn time(&self) -> f64 {
        self.state.step as f64 * self.world.dt
    }

    pub fn positions(&self) -> &[Vector<D>] {
        &self.state.q
    }

    pub fn velocities(&self) -> &[Vector<D>] {
        &self.state.p
    }

    /// Each agent's own goal (m): the target, or the agent's goal when the agents have their own.
    pub fn goals(&self) -> &[Vector<D>] {
        &self.state.goals
    }

    /// Controls at the current state (m/s²): what the next step applies.
    pub fn controls(&self) -> &[Vector<D>] {
        &self.state.u
    }

    /// The neighbour lists of the true positions at the current state.
    pub fn neighbours(&self) -> &Neighbours {
        self.work.neighbours()
    }

    /// How many times the neighbour candidates were searched anew (the other steps only filtered them).
    pub fn neighbour_rebuilds(&self) -> u64 {
        self.work.neighbour_rebuilds()
    }

    pub fn metrics(&self) -> &Metrics {
        &self.metrics
    }

    /// From now on the steps leave the run's measures ([`Simulation::metrics`]) as they are, for a
    /// caller that measures what it needs itself (an environment); nothing else a step does changes.
    pub fn skip_measures(&mut self) {
        self.work.unmeasured = true;
    }

    /// What the safety filter did to each AUV's control at the current state.
    pub fn interventions(&self) -> &[Intervention] {
        self.work.interventions()
    }

    /// The run's measures so far and each feature's report (see [`RunReport`]).
    pub fn report(&self) -> RunReport {
        let mut report = self.report_without_series();
        report.measures.series = self.metrics.series.clone();
        report
    }

    /// [`Simulation::report`] with empty `series`, for a caller that reads them in place
    /// (`metrics().series`) instead of copying them.
    pub fn report_without_series(&self) -> RunReport {
        let s = &self.state;
        RunReport {
            measures: self.metrics.report_without_series(),
            navigation: s.navigation.as_ref().map(|n| n.report()),
            escape: s.escape.as_ref().map(|e| e.report()),
            guidance: s.guidance.as_ref().map(PlanReport::of_guidance),
            acoustic: s.links.as_ref().map(|a| a.report()),
            stall: {
                let arrived = step::escape::arrived(&self.world, s);
                s.stalls.report(s.step, |i| arrived[i])
            },
            formation: s.formation.as_ref().map(|f| f.report()),
        }
    }

    /// Why the numeric guard stopped the run (see [`crate::guard`]), if it did.
    pub fn divergence(&self) -> Option<&Divergence> {
        self.state.divergence.as_ref()
    }

    /// One step under the control law: advance to the next state, then decide at it. Does nothing once
    /// the numeric guard has stopped the run.
    pub fn step(&mut self) {
        let _ = self.run(&step::advance()) && self.run(&step::decide());
        self.decided = true;
    }

    /// What the law decides at the current state, the simulation unchanged (a copy of its state
    /// decides): the commands [`Simulation::step`] would apply next. After [`Simulation::step_with_controls`]
    /// the state has not been decided by the law, so the copy decides now.
    pub fn law_decision(&self) -> Decision<D> {
        let (mut state, mut work, mut metrics) =
            (self.state.clone(), self.work.clone(), self.metrics.clone());
        if !self.decided {
            let _ = step::run(
                &step::decide(),
                &self.world,
                &mut state,
                &mut work,
                &mut metrics,
            );
        }
        Decision {
            state,
            work,
            metrics,
            step: self.state.step,
        }
    }

    /// Carries out the law's `decision` made at the current state ([`Simulation::law_decision`]), as
    /// [`Simulation::step`] does its own: advance, then the law decides at the new state. Refuses a
    /// decision made at another step.
    pub fn step_decided(&mut self, decision: Decision<D>) -> Result<()> {
        self.soundness()?;
        if decision.step != self.state.step {
            return Err(Error::invalid(
                "decision",
                decision.step,
                format!("was made at step {}, not at this state's", decision.step),
            ));
        }
        (self.state, self.work, self.metrics) = (decision.state, decision.work, decision.metrics);
        self.step();
        self.soundness()
    }

    /// One step under commanded accelerations `u` (m/s², one per agent) given from outside, a policy's,
    /// instead of the control law's: decide with u in the law's place (with a safety filter, u goes
    /// through it as the law's does, a shield: [`Simulation::interventions`] says what it changed), then
    /// advance; the new state is sensed and measured (the applied u counts in the control effort), and
    /// no law is evaluated at it, so [`Simulation::controls`] returns the u applied. Refuses a u of the
    /// wrong length or not finite, changing nothing, and a run the numeric guard has stopped; an error if the step met a crowd the neighbour search does
    /// not take ([`Simulation::crowding`]).
    pub fn step_with_controls(&mut self, u: &[Vector<D>]) -> Result<()> {
        if u.len() != self.state.q.len() {
            return Err(Error::Shape(format!(
                "{} controls for {} agents",
                u.len(),
                self.state.q.len()
            )));
        }
        if let Some(i) = u.iter().position(|ui| !ui.is_finite()) {
            return Err(Error::invalid(
                format!("controls[{i}]"),
                format!("{:?}", u[i].0),
                "must be finite (m/s²)",
            ));
        }
        if self.state.divergence.is_none() {
            self.state.u.copy_from_slice(u);
            self.work.given = true;
            let _ = self.run(&step::decide()) && self.run(&step::advance());
            self.work.given = false;
            self.decided = false;
        }
        self.soundness()
    }

    /// Ok while the numeric guard has not stopped the run; else the error that says where and why (a
    /// crowd the neighbour search does not take, or a quantity that diverged).
    fn soundness(&self) -> Result<()> {
        match &self.state.divergence {
            None => Ok(()),
            Some(d) if d.quantity == "crowding" => Err(Error::invalid(
                format!("q[{}]", d.agent),
                &d.value,
                &d.cause,
            )),
            Some(d) => Err(Error::invalid(
                format!("agents[{}]", d.agent),
                &d.value,
                format!(
                    "its {} diverged at t = {} s (step {}): {}",
                    d.quantity, d.t, d.step, d.cause
                ),
            )),
        }
    }

    fn record(&mut self, sink: &mut impl FrameSink<D>) {
        let (world, s) = (&self.world, &self.state);
        let t = self.time();
        sink.frame(&Frame {
            step: s.step,
            t,
            q: &s.q,
            p: &s.p,
            u: &s.u,
            obstacles: world.has_moving_obstacles().then_some(&s.obstacles[..]),
        });
        self.metrics.observe_frame(
            world,
            &s.obstacles,
            t,
            &s.q,
            &s.p,
            self.work.neighbours(),
            self.lattice_spacing,
            s.navigation.as_ref(),
        );
    }

    /// The crowd a neighbour search of the current state met (its lists were then left empty, see
    /// [`crate::neighbors::MAX_PER_CELL`]), if one did: it stops the run as a divergence does.
    pub fn crowding(&self) -> Option<&Crowding> {
        self.work.crowding(&self.state)
    }

    /// Advances `steps` steps, handing `sink` a frame at every step number divisible by `record_every`
    /// (step 0 included, on the first call), each with the state and the control evaluated at it.
    /// Stops at the first step whose state is not finite (the numeric guard; that frame is not
    /// recorded): [`Simulation::divergence`] then says why, and later calls do nothing.
    pub fn advance(
        &mut self,
        steps: u64,
        record_every: u64,
        sink: &mut (impl FrameSink<D> + Send),
    ) {
        if parallel::is_parallel(self.state.q.len()) {
            // The loop runs on a pool thread, so each parallel pass splits its work there rather
            // than waking the pool from outside and sleeping until it is done.
            rayon::scope(|_| self.advance_here(steps, record_every, sink));
        } else {
            self.advance_here(steps, record_every, sink);
        }
    }

    fn advance_here(
        &mut self,
        steps: u64,
        record_every: u64,
        sink: &mut (impl FrameSink<D> + Send),
    ) {
        let every = record_every.max(1);
        let first = self.state.step + 1;
        let last = self.state.step + steps;
        let frames = (last / every - (first - 1) / every) as usize + 1;
        sink.expect(frames, self.state.q.len());
        self.metrics.series.reserve(frames);
        if self.state.divergence.is_some() {
            return;
        }
        if self.state.step == 0 && self.metrics.series.t.is_empty() {
            self.record(sink);
        }
        for _ in 0..steps {
            self.metrics.frame_next = (self.state.step + 1) % every == 0;
            let sound = self.run(&step::advance()) && self.run(&step::decide());
            self.metrics.frame_next = false;
            if !sound {
                return;
            }
            if self.state.step % every == 0 {
                self.record(sink);
            }
        }
    }
}
