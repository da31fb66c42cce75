//! A world description as data (JSON, as written by Shoal's scenario layer) and the world compiled from
//! it: everything but the agents' state, validated once and never changed by a run.

use crate::acoustic::AcousticSpec;
use crate::control::{Law, Term};
use crate::current::{Current, CurrentSpec};
use crate::dynamics::{Vehicle, VehicleSpec};
use crate::error::{Error, Result};
use crate::escape::{Escape, EscapeSpec};
use crate::formation::{FormationLaw, FormationSpec};
use crate::navigation::NavigationSpec;
use crate::obstacles::{compile_obstacles, Obstacle, ObstacleSpec, Obstacles};
use crate::planning::{grid::Grid, region, Flyability, GuidanceSpec, PlanReport};
use crate::safety::{Filter, SafetySpec};
use crate::stall::StallSpec;
use crate::vector::{point, Vector};
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// The target g (m) and the radius of the safe area around it (m).
#[derive(Clone, Debug, Deserialize, JsonSchema, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct TargetSpec {
    pub position: Vec<f64>,
    /// R_safe (m), > 0: an AUV has arrived once ‖q_i − g‖ ≤ R_safe.
    pub safe_radius: f64,
    /// The radius (m), ≥ 0, of the region around g the attraction stops at: the pull acts on the
    /// distance to its edge and vanishes inside, so a swarm settles in a region its own size instead of
    /// pressing into one point; 0: the point g (the paper).
    #[serde(default)]
    pub settle_radius: f64,
}

/// Everything but the agents' state: dimension, integrator, target, obstacles and control law.
#[derive(Clone, Debug, Deserialize, JsonSchema, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct WorldSpec {
    /// Spatial dimension D, 2 or 3.
    pub dim: usize,
    /// Time step dt (s), > 0.
    pub dt: f64,
    /// Optional speed cap (m/s), > 0: the double integrator's speed limit (also `vehicle.v_max`).
    #[serde(default)]
    pub v_max: Option<f64>,
    /// The vehicle model; absent: the paper's double integrator.
    #[serde(default)]
    pub vehicle: VehicleSpec,
    pub target: TargetSpec,
    #[serde(default)]
    pub obstacles: Vec<ObstacleSpec>,
    pub terms: Vec<Term>,
    /// An ocean current that drifts the AUVs (see [`crate::current`]); absent: still water.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub current: Option<CurrentSpec>,
    /// Stall detection and escape from local minima (see [`crate::escape`]); absent: none.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub escape: Option<EscapeSpec>,
    /// Acoustic links with range, latency, loss and noise (see [`crate::acoustic`]); absent: perfect.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub acoustic: Option<AcousticSpec>,
    /// Global guidance along a planned way (see [`crate::planning`]); absent: the target terms pull
    /// straight toward the target.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub guidance: Option<GuidanceSpec>,
    /// Navigation that drifts: each AUV acts on its own estimate of its state, dead reckoned and fixed
    /// acoustically (see [`crate::navigation`]); absent: every AUV knows its true state.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub navigation: Option<NavigationSpec>,
    /// The separation and clearance a safe run keeps, and the filter that keeps them (see
    /// [`crate::safety`]); absent: neither measured nor kept.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub safety: Option<SafetySpec>,
    /// Each agent's own goal (m), one per agent: where its target terms pull and where it arrives
    /// (within the safe radius); absent: the target, for every agent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub goals: Option<Vec<Vec<f64>>>,
    /// Whether the goals are assigned to the agents anew at the start, the sum of the squared lengths of
    /// their ways made least (see [`crate::planning::assign`]); needs `goals`.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub assign_goals: bool,
    /// Stall detection (see [`crate::stall`]); absent: its defaults. Every run watches for stalls.
    #[serde(default)]
    pub stall: StallSpec,
    /// A formation kept round a reference point on waypoints (see [`crate::formation`]); absent: the
    /// law's own shape (the α-lattice).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub formation: Option<FormationSpec>,
}

impl WorldSpec {
    pub fn from_json(text: &str) -> Result<Self> {
        serde_json::from_str(text).map_err(|e| Error::Parse(e.to_string()))
    }
}

/// Neighbour-search radius (m) for the measures (separations, the proximity graph) in a world whose law
/// and filter do not look at neighbours.
pub const DEFAULT_PROXIMITY_RANGE: f64 = 10.0;

/// The compiled world: parameters, the obstacles as written with their motion and their index, the
/// control law and the safety filter. Immutable: a simulation's changing data (states, obstacle poses,
/// link buffers) is in its [`crate::State`].
#[derive(Clone, Debug)]
pub struct World<const D: usize> {
    pub dt: f64,
    pub vehicle: Vehicle,
    pub safe_radius: f64,
    /// The control law and its target.
    pub law: Law<D>,
    /// The safety filter, if the world has one.
    pub filter: Option<Filter>,
    /// The obstacles and the index of those that may act where: within the reach of the law's terms, of
    /// the filter and of the required clearance.
    pub obstacles: Obstacles<D>,
    /// The water's velocity field, if any.
    pub current: Option<Current<D>>,
    /// Stall detection and escape, validated.
    pub escape: Option<EscapeSpec>,
    /// Acoustic links, validated; None: every AUV knows its neighbours' true states.
    pub acoustic: Option<AcousticSpec>,
    /// Global guidance, validated; None: none.
    pub guidance: Option<GuidanceSpec>,
    /// Drifting navigation, validated; None: every AUV knows its true state.
    pub navigation: Option<NavigationSpec>,
    /// The separation and clearance measured (and, with a filter, kept), validated.
    pub safety: Option<SafetySpec>,
    /// Each agent's own goal (m), when the agents have their own; else the target is every agent's.
    pub goals: Option<Vec<Vector<D>>>,
    /// Whether the goals are assigned to the agents anew at the start.
    pub assign_goals: bool,
    /// Stall detection, validated.
    pub stall: StallSpec,
    /// How far (m) the law and the filter look for neighbours; 0 if neither does.
    pub interaction_range: f64,
    /// The formation and its law, if the world keeps one.
    pub formation: Option<FormationLaw<D>>,
    /// A formation with guidance as made when its start was checked (its legs planned), with the
    /// positions it was made for: the run's start from them takes it rather than plan the legs again.
    pub(crate) planned: std::sync::OnceLock<(Vec<Vector<D>>, crate::formation::Formation<D>)>,
}

impl<const D: usize> World<D> {
    pub fn new(spec: &WorldSpec) -> Result<Self> {
        if spec.dim != D {
            return Err(Error::invalid("dim", spec.dim, format!("expected {D}")));
        }
        if !(spec.dt.is_finite() && spec.dt > 0.0) {
            return Err(Error::invalid(
                "dt",
                spec.dt,
                "must be a finite time step > 0 s",
            ));
        }
        if let Some(v) = spec.v_max {
            if !(v.is_finite() && v > 0.0) {
                return Err(Error::invalid("v_max", v, "must be a finite speed > 0 m/s"));
            }
        }
        let mut vehicle = Vehicle::new(&spec.vehicle, D, spec.v_max)?;
        // A law that sets every velocity as RVO2 does flies a point without dynamics as RVO2 flies it.
        let sets_velocity = !spec.terms.is_empty()
            && spec
                .terms
                .iter()
                .all(|t| matches!(t, Term::Orca(o) if o.time_step == spec.dt));
        if sets_velocity {
            vehicle = vehicle.flown_by_velocity();
        }
        if !(spec.target.safe_radius.is_finite() && spec.target.safe_radius > 0.0) {
            return Err(Error::invalid(
                "target.safe_radius",
                spec.target.safe_radius,
                "must be a finite radius > 0 m",
            ));
        }
        let target = point::<D>(&spec.target.position, "target.position")?;
        let obstacles = compile_obstacles::<D>(&spec.obstacles)?;
        let current = spec.current.as_ref().map(Current::new).transpose()?;
        if let Some(e) = &spec.escape {
            Escape::<D>::new(e, Vec::new())?;
        }
        let goals = match &spec.goals {
            Some(rows) => Some(
                rows.iter()
                    .enumerate()
                    .map(|(i, g)| point::<D>(g, &format!("goals[{i}]")))
                    .collect::<Result<Vec<_>>>()?,
            ),
            None => None,
        };
        if spec.assign_goals && spec.goals.is_none() {
            return Err(Error::invalid(
                "assign_goals",
                "true",
                "assigns the agents' own goals: give goals too",
            ));
        }
        spec.stall.validate()?;
        if let Some(a) = &spec.acoustic {
            a.validate()?;
        }
        if let Some(n) = &spec.navigation {
            n.validate()?;
        }
        if let Some(g) = &spec.guidance {
            g.validate::<D>()?;
            if spec.escape.is_some() {
                return Err(Error::invalid(
                    "escape",
                    "on",
                    "cannot be given with [guidance], which takes its place (the planned way goes round \
                     what the escape would climb out of): give one of them",
                ));
            }
            let required = spec.safety.as_ref().map_or(0.0, |s| s.clearance);
            if g.clearance < required {
                return Err(Error::invalid(
                    "guidance.clearance",
                    g.clearance,
                    format!(
                        "must be at least the required clearance, {required} m (safety.clearance)"
                    ),
                ));
            }
        }
        let filter = match &spec.safety {
            Some(safety) => Filter::new(safety, vehicle.capability(D), spec.dt)?,
            None => None,
        };
        let law = Law::new(spec.terms.clone(), target, &obstacles)?
            .settling_at(spec.target.settle_radius)?;
        // Beyond every surface the index reaches the required clearance and what the filter sees.
        let clearance = spec.safety.as_ref().map_or(0.0, |s| s.clearance);
        let beyond = filter
            .as_ref()
            .map_or(clearance, |f| clearance.max(f.obstacle_range()));
        let reach: Vec<Option<f64>> = obstacles
            .iter()
            .enumerate()
            .map(|(k, o)| law.reach(k, o, o.r_ref + beyond))
            .collect();
        let formation = spec
            .formation
            .as_ref()
            .map(|f| {
                let clearance = spec.safety.as_ref().map_or(0.0, |s| s.clearance);
                let mut f = FormationLaw::new(f, &law, &vehicle.capability(D), clearance)?;
                // With guidance the formation's reference point flies the planned way (its legs).
                f.guidance = spec.guidance.clone();
                Ok(f)
            })
            .transpose()?;
        if formation.is_some() && spec.escape.is_some() {
            return Err(Error::invalid(
                "formation",
                "on",
                "steers the AUVs along its own waypoints: give it without escape",
            ));
        }
        let interaction_range = filter
            .as_ref()
            .map_or(law.interaction_range(), |f| {
                law.interaction_range().max(f.neighbour_range())
            })
            .max(formation.as_ref().map_or(0.0, |f| f.interaction_range()));
        Ok(World {
            guidance: spec.guidance.clone().filter(|_| formation.is_none()),
            navigation: spec.navigation.clone(),
            acoustic: spec.acoustic.clone(),
            safety: spec.safety.clone(),
            goals,
            assign_goals: spec.assign_goals,
            stall: spec.stall.clone(),
            current,
            escape: spec.escape.clone(),
            dt: spec.dt,
            vehicle,
            safe_radius: spec.target.safe_radius,
            law,
            filter,
            obstacles: Obstacles::new(obstacles, &reach),
            interaction_range,
            formation,
            planned: std::sync::OnceLock::new(),
        })
    }

    /// Every agent's goal (m): its own, or the target, for `n` agents.
    pub fn goals_of(&self, n: usize) -> Vec<Vector<D>> {
        match &self.goals {
            Some(goals) => goals.clone(),
            None => vec![self.law.target(); n],
        }
    }

    /// Whether any obstacle moves.
    pub fn has_moving_obstacles(&self) -> bool {
        self.obstacles.moves()
    }

    /// Every obstacle where it is at time t (s).
    pub fn obstacles_at(&self, t: f64) -> Vec<Obstacle<D>> {
        self.obstacles.at(t)
    }

    /// Puts `poses` (one per obstacle) where the obstacles are at time t (s); fixed ones stay.
    pub fn pose_obstacles(&self, t: f64, poses: &mut [Obstacle<D>]) {
        self.obstacles.pose(t, poses);
    }

    /// The guidance's spec; an error for a world without guidance.
    fn guidance_spec(&self) -> Result<&GuidanceSpec> {
        self.guidance.as_ref().ok_or_else(|| {
            Error::invalid("guidance", "none", "the world has no guidance to plan with")
        })
    }

    /// What the world's guidance plans for starts `q` (m), the obstacles where they are at t = 0, by
    /// `algorithm` (see [`PlanReport::plan`]). Refuses a world without guidance.
    pub fn plan(&self, q: &[Vector<D>], algorithm: Option<&str>) -> Result<PlanReport> {
        let spec = self.guidance_spec()?;
        let obstacles = self.obstacles_at(0.0);
        PlanReport::plan(
            spec,
            &obstacles,
            q,
            self.law.target(),
            self.safe_radius,
            algorithm,
            self.flyability().as_ref(),
        )
    }

    /// The cells of the grid [`World::plan`] would plan on for starts `q` (m), without making it (its
    /// `cells`); the same error as the plan's where the grid cannot be made or there is no guidance.
    pub fn plan_cells(&self, q: &[Vector<D>]) -> Result<usize> {
        let spec = self.guidance_spec()?;
        let obstacles = self.obstacles_at(0.0);
        let (lo, hi) = region(spec, &obstacles, q, self.law.target(), self.safe_radius);
        Ok(Grid::size_over(lo, hi, spec.resolution)?.iter().product())
    }

    /// Whether every start in `q` (m) surely has a way to the target's safe area, as [`World::plan`]
    /// would find, found without its field ([`crate::planning::surely_reachable`]); false where only
    /// the plan can tell, and without guidance or with ways kept to where the law can fly.
    pub fn surely_reachable(&self, q: &[Vector<D>]) -> Result<bool> {
        let Some(spec) = self.guidance.as_ref().filter(|g| !g.flyable) else {
            return Ok(false);
        };
        let obstacles = self.obstacles_at(0.0);
        let target = self.law.target();
        let (lo, hi) = crate::planning::region(spec, &obstacles, q, target, self.safe_radius);
        let grid = crate::planning::grid::Grid::new(lo, hi, spec.resolution)?;
        let goal = (target, self.safe_radius, spec.clearance);
        Ok(crate::planning::surely_reachable(grid, &obstacles, q, goal))
    }

    /// With guidance that keeps its ways to where the law can fly: the law, the obstacle index and the
    /// largest push-to-pull ratio (see [`Flyability`]).
    pub fn flyability(&self) -> Option<Flyability<'_, D>> {
        let spec = self.guidance.as_ref().filter(|g| g.flyable)?;
        Some(Flyability {
            law: &self.law,
            index: &self.obstacles,
            ratio: spec.push_ratio,
        })
    }

    /// The neighbour-search radius (m) of a step: the law's and the filter's, or
    /// [`DEFAULT_PROXIMITY_RANGE`] for the measures when neither looks at neighbours.
    pub fn sensing_range(&self) -> f64 {
        match self.interaction_range {
            r if r > 0.0 => r,
            _ => DEFAULT_PROXIMITY_RANGE,
        }
    }

    /// As [`World::check_state`], and a formation's legs planned with guidance, so that a leg it cannot
    /// fly is refused before the run (kept for the run's start from `q`, which takes it).
    pub fn check_start(&self, q: &[Vector<D>], p: &[Vector<D>]) -> Result<()> {
        self.check_state(q, p)?;
        if let Some(f) = self.formation.as_ref().filter(|f| f.guidance.is_some()) {
            if self.planned.get().is_some_and(|(at, _)| at == q) {
                return Ok(());
            }
            let obstacles = self.obstacles_at(0.0);
            let formation =
                crate::formation::Formation::new(f, q, self.law.target(), self.dt, &obstacles)?;
            // The first start checked is kept (a world is checked once, for the start it runs from).
            let _ = self.planned.set((q.to_vec(), formation));
        }
        Ok(())
    }

    /// Checks an initial state: finite values, at least one agent, no agent inside an obstacle (where it
    /// is at t = 0), none faster than its vehicle can go, and with guidance, a planning grid that is not
    /// too large.
    pub fn check_state(&self, q: &[Vector<D>], p: &[Vector<D>]) -> Result<()> {
        if q.is_empty() {
            return Err(Error::invalid(
                "agents.positions",
                "[]",
                "needs at least one agent",
            ));
        }
        if q.len() != p.len() {
            return Err(Error::Shape(format!(
                "{} positions but {} velocities",
                q.len(),
                p.len()
            )));
        }
        if let Some(goals) = &self.goals {
            if goals.len() != q.len() {
                return Err(Error::invalid(
                    "goals",
                    format!("{} goals", goals.len()),
                    format!("must have one goal per agent ({})", q.len()),
                ));
            }
        }
        if let Some(f) = &self.formation {
            f.spec.check_swarm(q.len())?;
        }
        let obstacles = self.obstacles_at(0.0);
        for (i, (qi, pi)) in q.iter().zip(p).enumerate() {
            if !qi.is_finite() {
                return Err(Error::invalid(
                    format!("agents.positions[{i}]"),
                    format!("{:?}", qi.0),
                    "must be finite",
                ));
            }
            if !pi.is_finite() {
                return Err(Error::invalid(
                    format!("agents.velocities[{i}]"),
                    format!("{:?}", pi.0),
                    "must be finite",
                ));
            }
            // Every obstacle that contains a point is among its nearby ones (its region covers it).
            for &k in self.obstacles.near(*qi) {
                let obstacle = &obstacles[k as usize];
                if obstacle.clearance(*qi) <= 0.0 {
                    return Err(Error::invalid(
                        format!("agents.positions[{i}]"),
                        format!("{:?}", qi.0),
                        format!("starts inside obstacle {k} ({})", obstacle.describe()),
                    ));
                }
            }
        }
        if let Some(g) = &self.guidance {
            // The planning grid these starts need must be one that can be made.
            let target = self.law.target();
            let (lo, hi) = region(g, &obstacles, q, target, self.safe_radius);
            Grid::size_over(lo, hi, g.resolution)?;
        }
        self.vehicle
            .initial_state(q, p, self.law.target())
            .map(|_| ())
    }
}
