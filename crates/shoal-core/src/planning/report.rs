//! What a plan says of a swarm's starts, as reported to the caller.

use super::flyable::Flyability;
use super::guidance::{centre_start, Guidance};
use super::plan::{length, region, NoWay, Plan};
use super::spec::{Algorithm, GuidanceSpec};
use crate::error::{Error, Result};
use crate::obstacles::Obstacle;
use crate::vector::Vector;
use serde::Serialize;

/// What a plan says of starts q (N of them): whether each is `reachable` and, where not, why (`reasons`,
/// "" where reachable; both None for A*, which plans one way only); the `path` (K × D, m) from the start
/// nearest the swarm's centre (empty without a way) and its length `path_length_m`; the time it took
/// (`planning_time_s`, wall clock), the grid (`cells`, `resolution_m`), the `clearance_m` it keeps, the
/// `algorithm`; with guidance in a run, the `replans` after the first.
#[derive(Clone, Debug, Serialize)]
pub struct PlanReport {
    pub reachable: Option<Vec<bool>>,
    pub reasons: Option<Vec<String>>,
    pub path: Vec<Vec<f64>>,
    pub path_length_m: f64,
    pub planning_time_s: f64,
    pub cells: usize,
    pub resolution_m: f64,
    pub clearance_m: f64,
    /// With ways kept to where the law can fly: the largest push-to-pull ratio on a way, and the cells
    /// free of obstacles by the clearance that the law cannot fly.
    pub push_ratio: Option<f64>,
    pub strained_cells: usize,
    pub algorithm: &'static str,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub replans: Option<u64>,
}

impl PlanReport {
    fn new<const D: usize>(
        plan: &Plan<D>,
        reach: &[std::result::Result<(), NoWay>],
        path: &[Vector<D>],
    ) -> Self {
        let reach: Vec<_> = reach.iter().map(|r| r.clone().err()).collect();
        PlanReport {
            reachable: Some(reach.iter().map(Option::is_none).collect()),
            reasons: Some(
                reach
                    .iter()
                    .map(|r| r.as_ref().map_or(String::new(), NoWay::describe))
                    .collect(),
            ),
            path: path.iter().map(|x| x.0.to_vec()).collect(),
            path_length_m: length(path),
            planning_time_s: plan.planning_time,
            cells: plan.grid.len(),
            resolution_m: plan.grid.h,
            clearance_m: plan.clearance,
            push_ratio: plan.push_ratio,
            strained_cells: plan.strained_cells,
            algorithm: match plan.algorithm {
                Algorithm::FastMarching => "fast_marching",
                Algorithm::Dijkstra => "dijkstra",
            },
            replans: None,
        }
    }

    /// The report of a run's guidance: its first plan for the starts, and the replans since.
    pub fn of_guidance<const D: usize>(g: &Guidance<D>) -> Self {
        let mut report = Self::new(g.plan(), &g.reach, &g.path);
        report.replans = Some(g.replans);
        report.planning_time_s = g.first_planning_time;
        report
    }

    /// Plans for starts `q` (m) with `spec` among `obstacles` toward `target` (m) and its safe area
    /// (`safe_radius`, m), by `algorithm` ("fast_marching", "dijkstra" or "astar"; None: the spec's).
    #[allow(clippy::too_many_arguments)]
    pub fn plan<const D: usize>(
        spec: &GuidanceSpec,
        obstacles: &[Obstacle<D>],
        q: &[Vector<D>],
        target: Vector<D>,
        safe_radius: f64,
        algorithm: Option<&str>,
        law: Option<&Flyability<D>>,
    ) -> Result<Self> {
        let (algorithm, astar) = match algorithm {
            None => (spec.algorithm, false),
            Some("fast_marching") => (Algorithm::FastMarching, false),
            Some("dijkstra") => (Algorithm::Dijkstra, false),
            Some("astar") => (Algorithm::Dijkstra, true),
            Some(other) => {
                return Err(Error::invalid(
                    "algorithm",
                    format!("{other:?}"),
                    "must be fast_marching, dijkstra or astar",
                ))
            }
        };
        let clock = std::time::Instant::now();
        let bounds = region(spec, obstacles, q, target, safe_radius);
        // A* needs only the classified grid: no field is computed for it.
        let field = (!astar).then_some(algorithm);
        let goal = (target, safe_radius);
        let plan = Plan::with_algorithm(spec, bounds, obstacles, goal, field, law)?;
        let path = centre_start(q)
            .and_then(|(_, s)| {
                if astar {
                    plan.astar_path(s)
                } else {
                    plan.path(s)
                }
            })
            .unwrap_or_default();
        let time = clock.elapsed().as_secs_f64();
        let reach: Vec<_> = q
            .iter()
            .map(|&qi| plan.reach(qi, law.map(|l| (l, obstacles))))
            .collect();
        let mut report = Self::new(&plan, &reach, &path);
        report.planning_time_s = time;
        if astar {
            (report.algorithm, report.reachable, report.reasons) = ("astar", None, None);
        }
        Ok(report)
    }
}
