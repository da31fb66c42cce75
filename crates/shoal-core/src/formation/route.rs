//! A formation's way round obstacles with `[guidance]` (docs/formations.md, "Ways round obstacles"):
//! each transit leg of the reference point (to every waypoint, and to the survey's first line) is
//! planned by the guidance planner ([`crate::planning::Plan`]) among the obstacles that do not move,
//! pulled taut, and its corners become waypoints of their own.
//!
//! A leg is planned twice. **Wide**: the reference point keeps w + s/2 + c from every obstacle (w the
//! largest half-width across the way, and half-height of layers, of every shape it is given, s the
//! spacing, c the guidance's clearance), so each slot keeps s/2 + c beside the way: the margin the
//! narrow rule asks of a shape that fits (a column's half-width is 0, not its length: it passes where
//! its head does). **Narrow** (with `narrow`): the same for the narrow shape, and the narrow rule takes
//! that shape where the way is too narrow for the one in force. The wide way is flown unless it does
//! not exist or is longer than the narrow one by more than [`reshape_allowance`]. A leg with neither is flown on the reference point's
//! own way (the guidance's clearance c) only where an end of it (the start, or a waypoint) is itself
//! nearer an obstacle than those plans keep, so the formation forms or ends beside it; otherwise a
//! passage on it is too narrow for the shape and the leg is refused, naming it (and `narrow`, if not
//! given), as is a leg without even the reference point's own way.

use super::shape::{offsets, radius};
use super::FormationLaw;
use crate::error::{Error, Result};
use crate::obstacles::Obstacle;
use crate::planning::{length, region, GuidanceSpec, NoWay, Plan};
use crate::vector::Vector;

/// One leg's end and the key that names it in an error, with its value as written.
pub struct Leg<const D: usize> {
    pub to: Vector<D>,
    pub key: String,
}

/// How far (m) the reference point may go round to keep the `wide` slots rather than take the
/// `narrow` ones: twice (there and back) the farthest an AUV may move changing between them, the sum
/// of the two shapes' radii, for while its AUVs change slots the reference point waits for them.
pub fn reshape_allowance<const D: usize>(wide: &[Vector<D>], narrow: &[Vector<D>]) -> f64 {
    2.0 * (radius(wide) + radius(narrow))
}

/// The reference point's way (m) from `start` (m) through `legs`, each planned among `obstacles` (those
/// that move are left out: they pass, and the local law meets them), for `n` AUVs: the corners of each
/// leg's way, then its end. The guidance's `flyable` and `replan_every` do not apply: the formation
/// law, not the target terms, flies the way, and the obstacles it is planned among stay where they are.
pub fn route<const D: usize>(
    law: &FormationLaw<D>,
    guidance: &GuidanceSpec,
    start: Vector<D>,
    legs: &[Leg<D>],
    n: usize,
    obstacles: &[Obstacle<D>],
) -> Result<Vec<Vector<D>>> {
    let spec = &law.spec;
    let fixed: Vec<Obstacle<D>> = obstacles.iter().filter(|o| !o.moves()).cloned().collect();
    if fixed.is_empty() {
        return Ok(legs.iter().map(|l| l.to).collect());
    }
    let layout = |shape, spacing, listed| {
        offsets::<D>(
            shape,
            spacing,
            n,
            spec.layers,
            spec.layer_spacing.unwrap_or(spacing),
            listed,
        )
    };
    // The wide shape: the widest of the shapes it is given (at the start and by the schedule).
    let mut shapes = vec![layout(spec.shape, spec.spacing, spec.slots.as_deref())];
    let mut spacing = spec.spacing;
    for r in &spec.schedule {
        let s = r.spacing.unwrap_or(spacing);
        shapes.push(layout(r.shape, s, None));
        spacing = spacing.max(s);
    }
    // The half-width (m) across the way (with layers, and half-height): the farthest slot off it.
    let across = |o: &[Vector<D>]| {
        o.iter()
            .map(|v| {
                let mut w = *v;
                w.0[0] = 0.0;
                w.norm()
            })
            .fold(0.0, f64::max)
    };
    let wide = shapes.iter().map(|o| across(o)).fold(0.0, f64::max);
    let narrow = spec.narrow.map(|shape| layout(shape, spacing, None));
    let room = 0.5 * spacing + guidance.clearance;
    let wide_spec = GuidanceSpec {
        clearance: wide + room,
        ..guidance.clone()
    };
    let narrow_spec = narrow.as_ref().map(|o| GuidanceSpec {
        clearance: across(o) + room,
        ..guidance.clone()
    });
    let mut points = vec![start];
    points.extend(legs.iter().map(|l| l.to));
    let allowance = narrow
        .as_ref()
        .map_or(0.0, |o| reshape_allowance(&shapes[0], o));
    // The leg's end is reached when the reference is within a spacing of it (then straight on to it).
    let arrive = spacing.max(guidance.resolution);
    let mut way = Vec::new();
    let mut from = start;
    let at = |v: Vector<D>| {
        let r: Vec<f64> = v.0.iter().map(|x| (x * 10.0).round() / 10.0).collect();
        format!("{r:?}")
    };
    for leg in legs {
        let plan_for = |s: &GuidanceSpec| -> Result<std::result::Result<Vec<Vector<D>>, NoWay>> {
            let bounds = region(s, &fixed, &points, leg.to, arrive);
            let plan = Plan::new(s, bounds, &fixed, leg.to, arrive, None)?;
            Ok(plan
                .reach(from, None)
                .and_then(|()| plan.path(from).ok_or(NoWay::NoWay)))
        };
        // An end of the leg nearer an obstacle than a plan keeps excuses that plan: there the
        // formation forms or ends beside the obstacle, its slots the law's to keep off it.
        let crowded = |s: &GuidanceSpec| {
            [from, leg.to]
                .iter()
                .any(|&p| fixed.iter().any(|o| o.clearance(p) < s.clearance))
        };
        let wide_way = plan_for(&wide_spec)?;
        let narrow_way = narrow_spec.as_ref().map(plan_for).transpose()?;
        let chosen = match (wide_way, narrow_way) {
            (Ok(w), Some(Ok(nw))) if length(&w) > length(&nw) + allowance => nw,
            (Ok(w), _) => w,
            (Err(_), Some(Ok(nw))) => nw,
            (Err(_), _) => {
                let excused = crowded(&wide_spec) && narrow_spec.as_ref().map_or(true, crowded);
                let bare = plan_for(guidance)?;
                let reason = match (&bare, excused, &narrow_spec) {
                    (Ok(b), true, _) => {
                        way.extend(b.iter().skip(1).copied().filter(|&p| (p - leg.to).norm() > 1e-9));
                        way.push(leg.to);
                        from = leg.to;
                        continue;
                    }
                    (Err(NoWay::TargetBlocked), _, _) => format!(
                        "lies in or within {:.1} m of an obstacle (the guidance's clearance): the \
                         formation's reference point cannot come to it",
                        guidance.clearance
                    ),
                    (Err(_), _, _) => format!(
                        "has no way from {} that keeps even the formation's reference point alone {:.1} m \
                         (the guidance's clearance) from every obstacle",
                        at(from),
                        guidance.clearance
                    ),
                    (Ok(_), false, None) => format!(
                        "has no way from {} that keeps every slot of the formation's {} ({:.1} m from \
                         its reference point across its way) {:.1} m (s/2 and the guidance's \
                         clearance) from every obstacle: give `narrow` (\"column\") to pass narrow \
                         places in another shape, or a smaller spacing",
                        at(from),
                        spec.shape.name(),
                        wide,
                        room
                    ),
                    (Ok(_), false, Some(s)) => format!(
                        "has no way from {} on which even the narrow shape ({}) fits: its reference \
                         point {:.1} m from every obstacle (its half-width, s/2 and the guidance's \
                         clearance); no way the formation can fly",
                        at(from),
                        spec.narrow.map_or("", |n| n.name()),
                        s.clearance
                    ),
                };
                return Err(Error::invalid(leg.key.clone(), at(leg.to), reason));
            }
        };
        // The corners (the way starts where the leg starts), then the leg's end itself.
        way.extend(
            chosen
                .into_iter()
                .skip(1)
                .filter(|&p| (p - leg.to).norm() > 1e-9),
        );
        way.push(leg.to);
        from = leg.to;
    }
    Ok(way)
}
