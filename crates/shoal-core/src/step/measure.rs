//! measure: the state just reached, against the truth: clearances, separations, collisions and arrivals,
//! path length and effort over the step that led to it, and the error of every AUV's estimate.

use super::Work;
use crate::metrics::Metrics;
use crate::state::State;
use crate::world::World;

pub(super) fn run<const D: usize>(
    w: &World<D>,
    s: &mut State<D>,
    x: &mut Work<D>,
    m: &mut Metrics,
) {
    if let Some(nav) = &mut s.navigation {
        nav.measure(&s.q);
    }
    if x.unmeasured {
        return;
    }
    // The step that led here applied the commands still held (the decision of this state comes after).
    let drift = (!x.drift.is_empty()).then_some(&x.drift[..]);
    let step = (s.step > 0 && x.previous.len() == s.q.len()).then_some((
        w.dt,
        &s.p[..],
        drift,
        &s.u[..],
        &x.previous[..],
    ));
    let t = s.step as f64 * w.dt;
    m.observe_state(w, &s.obstacles, t, &s.q, &s.goals, &x.neighbours, step);
}
