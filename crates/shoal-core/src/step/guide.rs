//! guide: with global guidance, every AUV's goal read from the navigation field at the position it
//! knows (the field planned again at its rate when obstacles move); neighbours are kept on one way.
//! With a formation, its reference point moved on and every AUV's slot placed (see
//! [`crate::formation`]).

use super::{Percepts, Work};
use crate::escape::Escape;
use crate::metrics::Metrics;
use crate::planning::Guidance;
use crate::state::State;
use crate::vector::Vector;
use crate::world::World;

pub(super) fn run<const D: usize>(
    w: &World<D>,
    s: &mut State<D>,
    x: &mut Work<D>,
    _: &mut Metrics,
) {
    if let (Some(f), Some(law)) = (&mut s.formation, &w.formation) {
        // Assigning slots anew cannot fail once it has been done at the start (the sizes only shrink).
        let assigned = f
            .update(
                law,
                s.step,
                w.dt,
                &s.q,
                &s.p,
                w.current.as_ref(),
                &s.obstacles,
            )
            .expect("slots assigned at the start are assigned again");
        // A formation that flies on past its end (a torpedo's) ends where its slots are: its AUVs'
        // arrival, and whether they are in at the end, is measured at them as they move.
        if assigned || law.flies_on() {
            f.final_slots(law.spec.leader, &mut s.goals);
        }
    }
    let Some(guidance) = &mut s.guidance else {
        return;
    };
    let seen = Percepts::from_parts(&s.q, &s.p, &s.navigation, s.links.is_some(), x);
    guidance.update(s.step, (seen.q, seen.p), &s.obstacles, seen.lists);
}

/// Where each AUV's target terms pull (m): an escape's sub-goals, or the guidance's goals, or each
/// AUV's own goal.
pub(super) fn goals<'a, const D: usize>(
    escape: &'a Option<Escape<D>>,
    guidance: &'a Option<Guidance<D>>,
    own: &'a [Vector<D>],
) -> &'a [Vector<D>] {
    match (escape, guidance) {
        (Some(e), _) => e.goals(),
        (None, Some(g)) => g.goals(),
        (None, None) => own,
    }
}
