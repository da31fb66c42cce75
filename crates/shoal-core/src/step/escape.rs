//! escape: after the commands it watches, the escape from local minima (see [`crate::escape`]), whose
//! sub-goals steer the law from the next decision on, and the watch for stalls (see [`crate::stall`]):
//! a stall is recorded with its likely cause and, with guidance, recovered from by planning again with
//! the passage it is held at closed, or, held outside a safe area where others have arrived, by letting
//! its AUVs in (see [`Guidance::let_in`]). It steers the law only: with commands given from outside it
//! waits.

use super::{Percepts, Work};
use crate::metrics::Metrics;
use crate::planning::{narrowest, Guidance, Passage};
use crate::stall::{Cause, Stalls};
use crate::state::State;
use crate::vector::Vector;
use crate::world::World;

/// How far ahead (m) along its way a stalled AUV's passage is looked for.
const AHEAD: f64 = 40.0;
/// The most passages a plan closes.
const MAX_CLOSURES: usize = 8;

pub(super) fn run<const D: usize>(
    w: &World<D>,
    s: &mut State<D>,
    x: &mut Work<D>,
    _: &mut Metrics,
) {
    if x.given {
        return;
    }
    if let Some(escape) = &mut s.escape {
        let seen = Percepts::from_parts(&s.q, &s.p, &s.navigation, s.links.is_some(), x);
        escape.update(
            seen.q,
            seen.p,
            &s.u,
            &s.goals,
            w.safe_radius,
            &s.obstacles,
            w.dt,
        );
    }
    watch(w, s);
}

/// Whether each AUV is within the safe area of its goal (in a formation its way is to its slot, which
/// moves).
pub(crate) fn arrived<const D: usize>(w: &World<D>, s: &State<D>) -> Vec<bool> {
    let goals = s.formation.as_ref().map_or(&s.goals[..], |f| f.slots());
    let safe2 = w.safe_radius * w.safe_radius;
    (0..s.q.len())
        .map(|i| (s.q[i] - goals[i]).norm_squared() <= safe2)
        .collect()
}

/// At a check: the AUVs newly stalled, in stalls of neighbours, each recorded with its cause and what
/// was done.
fn watch<const D: usize>(w: &World<D>, s: &mut State<D>) {
    if !s.stalls.checks(s.step) {
        return;
    }
    let arrived = arrived(w, s);
    let goals = s.formation.as_ref().map_or(&s.goals[..], |f| f.slots());
    let (q, guidance) = (&s.q, &s.guidance);
    let to_go = |i: usize, qi: Vector<D>| guidance.as_ref().and_then(|g| g.remaining(i, qi));
    let newly = s.stalls.check(s.step, q, goals, |i| arrived[i], to_go);
    if newly.is_empty() {
        return;
    }
    for auvs in Stalls::clusters(&newly, &s.q, w.sensing_range()) {
        let (cause, recovery, recovered) = diagnose(w, s, &auvs);
        s.stalls
            .record(s.step, &s.q, &auvs, cause, recovery, recovered);
    }
}

/// The likely cause of the stall of `auvs`, what was done about it, and whether it was recovered from.
fn diagnose<const D: usize>(
    w: &World<D>,
    s: &mut State<D>,
    auvs: &[usize],
) -> (Cause, String, bool) {
    let to_go = |i: usize| {
        s.guidance
            .as_ref()
            .and_then(|g| g.remaining(i, s.q[i]))
            .unwrap_or_else(|| (s.q[i] - s.goals[i]).norm())
    };
    let lead = auvs
        .iter()
        .copied()
        .min_by(|&a, &b| to_go(a).total_cmp(&to_go(b)).then(a.cmp(&b)))
        .unwrap_or(auvs[0]);
    let way = match &s.guidance {
        Some(g) => g.plan_of(lead).path(s.q[lead]),
        None => Some(vec![s.q[lead], s.goals[lead]]),
    };
    let Some(way) = way.filter(|w| w.len() > 1) else {
        // Outside the planned region (carried there by a current, say) the plan has no cell at all.
        let outside = s
            .guidance
            .as_ref()
            .is_some_and(|g| g.plan_of(lead).grid.locate(s.q[lead]).is_none());
        let (kind, text) = if outside {
            (
                "outside the plan",
                "outside the planned region, where its plan has no way (carried out of it, or beyond \
                 guidance.bounds)",
            )
        } else {
            (
                "no way",
                "where its plan has no way (nearer to an obstacle than the planning clearance)",
            )
        };
        let cause = Cause {
            kind: kind.into(),
            text: text.into(),
        };
        return (cause, "none".into(), false);
    };
    let passage = narrowest(&s.obstacles, &way, AHEAD).filter(|p| p.sides != (None, None));
    let home = s.goals[lead];
    let arrived_there = (0..s.q.len())
        .filter(|&j| s.goals[j] == home && (s.q[j] - home).norm() <= w.safe_radius)
        .count();
    let near_goal = (s.q[lead] - home).norm() <= w.safe_radius + 2.0 * w.sensing_range();
    // With goals of their own: the AUVs within the interaction range of the lead that have arrived at
    // theirs (or stepped aside from them to make room). Settled there without the formation term, they
    // hold still, and the lead's formation term binds it to them, in a hole of their lattice, as firmly
    // as the lattice holds a formation.
    let own_goals = s.goals.iter().any(|&g| g != home);
    let aside = s.guidance.as_ref().map(|g| g.making_room());
    let settled_round = (0..s.q.len())
        .filter(|&j| {
            own_goals
                && j != lead
                && (s.q[j] - s.q[lead]).norm() <= w.sensing_range()
                && ((s.q[j] - s.goals[j]).norm() <= w.safe_radius || aside.is_some_and(|a| a[j]))
        })
        .count();
    let alone =
        (0..s.q.len()).all(|j| j == lead || (s.q[j] - s.q[lead]).norm() > w.sensing_range());
    // What holds it, without the counts and widths, which change from one examination to the next.
    let kind = match &passage {
        Some(p) if !(near_goal && arrived_there > 0) => format!("passage {:?}", p.sides),
        _ if near_goal && arrived_there > 0 => "no room".into(),
        _ if settled_round > 0 => "held among settled AUVs".into(),
        _ if alone => "alone in open water".into(),
        _ => "held by the other AUVs".into(),
    };
    let text = match &passage {
        Some(p) if !(near_goal && arrived_there > 0) => match p.describe() {
            Some(d) if p.sides.1.is_some() => format!("in front of {d}"),
            Some(d) => format!("against {d}"),
            None => unreachable!("a passage with a side describes itself"),
        },
        _ if near_goal && arrived_there > 0 => format!(
            "outside the safe area of its goal, {:.1} m away, where {arrived_there} AUVs have \
             arrived: no room left",
            (s.q[lead] - home).norm()
        ),
        _ if settled_round > 0 => format!(
            "held among {settled_round} AUVs that have arrived at their own goals ({} stalled \
             together), no obstacle within {:.0} m of its way",
            auvs.len(),
            crate::planning::passage::OPEN
        ),
        _ if alone => format!(
            "in open water: no other AUV within {:.0} m, no obstacle within {:.0} m of its way (its \
             own law and vehicle hold it)",
            w.sensing_range(),
            crate::planning::passage::OPEN
        ),
        _ => format!(
            "held by the other AUVs ({} stalled together), no obstacle within {:.0} m of its way",
            auvs.len(),
            crate::planning::passage::OPEN
        ),
    };
    let (recovery, recovered) = match (&mut s.guidance, &passage) {
        _ if !w.stall.recover => ("none (stall.recover = false)".into(), false),
        (None, _) => (
            "none: without [guidance] no way round is planned".into(),
            false,
        ),
        (Some(g), _) if near_goal && arrived_there > 0 => {
            g.let_in(auvs, &s.q);
            (
                "let in without the formation term: the AUVs that have arrived give way".into(),
                true,
            )
        }
        (Some(g), None) if settled_round > 0 => {
            g.let_in(auvs, &s.q);
            (
                "let through without the formation term: the filter keeps it apart from them"
                    .into(),
                true,
            )
        }
        (Some(_), None) => ("none: no passage to close".into(), false),
        // A closure plans the whole group's way again, the AUVs moving through the passage too. On a
        // stall's first diagnosis the passage is the likely cause; a stall that has lasted another
        // window since is one the passage was left open for (others were passing it) or one a closure
        // did not end, and closing (more) then can shut the way its AUVs were getting through.
        (Some(_), Some(_)) if auvs.iter().any(|&i| s.stalls.examined_before(i)) => (
            "none: examined again, no passage closed (only a stall's first diagnosis closes one)"
                .into(),
            false,
        ),
        (Some(g), Some(p)) => close(g, &s.obstacles, (&s.q, &s.p), auvs, lead, p),
    };
    (Cause { kind, text }, recovery, recovered)
}

/// Plans the lead's region again with the passage `p` closed, if the stalled `auvs` then still have a
/// way and no AUV of the region is passing it.
fn close<const D: usize>(
    g: &mut Guidance<D>,
    obstacles: &[crate::obstacles::Obstacle<D>],
    (q, p): (&[Vector<D>], &[Vector<D>]),
    auvs: &[usize],
    lead: usize,
    passage: &Passage<D>,
) -> (String, bool) {
    let what = passage.describe().unwrap_or_default();
    let r = g.region_of(lead);
    let plan = g.plan_of(lead);
    if plan.closures.len() >= MAX_CLOSURES {
        return (
            format!("none: {MAX_CLOSURES} passages closed already"),
            false,
        );
    }
    let radius = 0.5 * passage.width.min(crate::planning::passage::OPEN) + plan.grid.h;
    let passing = (0..q.len()).any(|j| {
        g.region_of(j) == r
            && !auvs.contains(&j)
            && (q[j] - passage.at).norm() <= radius + plan.clearance
            && p[j].norm() > crate::planning::guidance::YIELD_SPEED
    });
    if passing {
        return (format!("none: other AUVs are passing {what}"), false);
    }
    let mut closures = plan.closures.clone();
    closures.push((passage.at, radius));
    let closed = plan.closed(obstacles, &closures);
    let way_for = |i: usize| {
        closed
            .grid
            .locate(q[i])
            .is_some_and(|c| closed.cost[c].is_finite())
    };
    if !auvs.iter().all(|&i| way_for(i)) {
        return (format!("none: closing {what} leaves no other way"), false);
    }
    let length = closed
        .grid
        .locate(q[lead])
        .map_or(f64::NAN, |c| closed.cost[c]);
    g.replace_plan(r, closed);
    (
        format!("planned again with {what} closed: a way round of {length:.0} m"),
        true,
    )
}
