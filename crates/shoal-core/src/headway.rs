//! Headway in a current, before a run: whether each AUV can make good its way to its goal against the
//! water (docs/currents.md).
//!
//! Along each AUV's way (the guidance's planned way from its start when the world has guidance, else
//! the straight line to its goal), sampled every metre or so, the best speed a vehicle of top speed V
//! through the water can make good along the way's direction d̂ in the current c there is
//!
//! ```text
//! s = c·d̂ + √(V² − |c − (c·d̂)d̂|²)      (−∞ when the current across the way exceeds V)
//! ```
//!
//! Where s ≤ 0 the current sweeps the vehicle off its way whatever it does: it has no headway. The
//! time to fly the way at that best speed, the current read where and when the vehicle would be
//! (a gridded current changes in time), is a lower bound on its arrival; for a vehicle the safety
//! filter governs (a REMUS: its cruise speed over the ground, docs/safety.md) that speed is at most the
//! governor's, which it flies at. In a uniform current the
//! straight line decides exactly: every place the vehicle can reach in time T is within VT of where the
//! water carries it, so the goal can be reached at all only if s > 0 along the straight line to it.
//! Without a current, or for a vehicle without a top speed, every way has headway.

use crate::current::Current;
use crate::planning::{region, Plan};
use crate::vector::Vector;
use crate::world::World;
use serde::Serialize;

/// How far apart (m) the way is sampled, at most.
const SPACING: f64 = 1.0;

/// What the current allows each AUV on its way, one value per AUV each.
#[derive(Clone, Debug, Default, Serialize)]
pub struct HeadwayReport {
    /// The least speed (m/s) it can make good along its way (+∞ without a current or a top speed);
    /// ≤ 0 where the current leaves it no headway.
    #[serde(rename = "made_good_m_s")]
    pub made_good: Vec<f64>,
    /// Where on its way (m) that least speed is; its start where it has headway everywhere.
    #[serde(rename = "at_m")]
    pub at: Vec<Vec<f64>>,
    /// The current's speed there (m/s).
    #[serde(rename = "current_m_s")]
    pub current: Vec<f64>,
    /// The time (s) its way takes at the best speed made good, within the cruise speed: a lower bound
    /// on its arrival (+∞ where it has no headway).
    #[serde(rename = "time_s")]
    pub time: Vec<f64>,
    /// Whether the goal cannot be reached at all, whatever the way: in a uniform current, no headway
    /// along the straight line to it.
    pub no_way: Vec<bool>,
    /// The vehicle's top speed through the water (m/s), if it has one.
    #[serde(rename = "top_speed_m_s")]
    pub top_speed: Option<f64>,
    /// The speed over the ground (m/s) the safety filter governs the vehicle to on its way, if any.
    #[serde(rename = "cruise_m_s")]
    pub cruise: Option<f64>,
}

/// The best speed (m/s) made good along unit direction `d` in current `c` (m/s) at top speed `v` (m/s).
pub fn made_good<const D: usize>(d: Vector<D>, c: Vector<D>, v: f64) -> f64 {
    let along = c.dot(d);
    let across2 = (c.norm_squared() - along * along).max(0.0);
    if across2 > v * v {
        f64::NEG_INFINITY
    } else {
        along + (v * v - across2).sqrt()
    }
}

/// The headway of every AUV starting at `q` (m) in `world`, its current read from t = 0.
pub fn headway<const D: usize>(world: &World<D>, q: &[Vector<D>]) -> HeadwayReport {
    let capability = world.vehicle.capability(D);
    let top = capability.v_max;
    let cruise = world
        .filter
        .as_ref()
        .filter(|_| capability.heading.is_some())
        .map(|f| f.cruise_speed())
        .filter(|v| v.is_finite());
    let n = q.len();
    let mut report = HeadwayReport {
        made_good: vec![f64::INFINITY; n],
        at: q.iter().map(|x| x.0.to_vec()).collect(),
        current: vec![0.0; n],
        time: vec![f64::NAN; n],
        no_way: vec![false; n],
        top_speed: top,
        cruise,
    };
    let (Some(current), Some(v)) = (&world.current, top) else {
        return report;
    };
    let goals = world.goals_of(n);
    let plan = world.guidance.as_ref().and_then(|spec| {
        let obstacles = world.obstacles_at(0.0);
        let (target, safe) = (world.law.target(), world.safe_radius);
        let bounds = region(spec, &obstacles, q, target, safe);
        // The way the run's guidance plans: through cells the law can fly, where it keeps to them.
        let law = world.flyability();
        Plan::new(spec, bounds, &obstacles, target, safe, law.as_ref()).ok()
    });
    for (i, (&start, &goal)) in q.iter().zip(&goals).enumerate() {
        let way = plan
            .as_ref()
            .and_then(|p| p.path(start))
            .unwrap_or_else(|| vec![start, goal]);
        let (least, at, speed, time) = fly(&way, current, v, cruise.unwrap_or(f64::INFINITY));
        report.made_good[i] = least;
        report.at[i] = at.0.to_vec();
        report.current[i] = speed;
        report.time[i] = time;
        if let Current::Uniform { velocity } = current {
            let straight = goal - start;
            let d = straight.unit_or_zero();
            report.no_way[i] =
                straight.norm() > world.safe_radius && made_good(d, *velocity, v) <= 0.0;
        }
    }
    report
}

/// Along the polyline `way` (m) in `current`, at top speed `v` (m/s): the least speed made good (m/s),
/// where (m), the current's speed there (m/s), and the time (s) the way takes at the best speed, within
/// `cruise` (m/s over the ground).
fn fly<const D: usize>(
    way: &[Vector<D>],
    current: &Current<D>,
    v: f64,
    cruise: f64,
) -> (f64, Vector<D>, f64, f64) {
    let mut least = (f64::INFINITY, way[0], 0.0);
    let mut t: f64 = 0.0;
    for leg in way.windows(2) {
        let (a, b) = (leg[0], leg[1]);
        let length = (b - a).norm();
        if length == 0.0 {
            continue;
        }
        let d = (b - a) * (1.0 / length);
        let pieces = (length / SPACING).ceil() as usize;
        let ds = length / pieces as f64;
        for k in 0..pieces {
            let at = a + d * (ds * (k as f64 + 0.5));
            let c = current.velocity(at, if t.is_finite() { t } else { 0.0 });
            let s = made_good(d, c, v);
            if s < least.0 {
                least = (s, at, c.norm());
            }
            t = if s > 0.0 {
                t + ds / s.min(cruise)
            } else {
                f64::INFINITY
            };
        }
    }
    (least.0, least.1, least.2, t)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_speed_made_good_is_the_best_ground_speed_along_the_way() {
        let d = Vector([1.0, 0.0]);
        // With the current: faster; against it: slower; across it at V: none left along.
        assert!((made_good(d, Vector([0.5, 0.0]), 1.0) - 1.5).abs() < 1e-12);
        assert!((made_good(d, Vector([-0.5, 0.0]), 1.0) - 0.5).abs() < 1e-12);
        assert!(made_good(d, Vector([0.0, 1.0]), 1.0).abs() < 1e-12);
        assert_eq!(made_good(d, Vector([0.0, 1.2]), 1.0), f64::NEG_INFINITY);
        // Brute force: the largest x-speed of c + w over |w| = V.
        let (c, v) = (Vector([-0.3, 0.6]), 0.9);
        let best = (0..100_000)
            .map(|k| {
                let a = k as f64 * std::f64::consts::TAU / 100_000.0;
                let g = c + Vector([a.cos(), a.sin()]) * v;
                if g.0[1].abs() < 1e-4 {
                    g.0[0]
                } else {
                    f64::NEG_INFINITY
                }
            })
            .fold(f64::NEG_INFINITY, f64::max);
        assert!((made_good(d, c, v) - best).abs() < 1e-3, "{best}");
    }
}
