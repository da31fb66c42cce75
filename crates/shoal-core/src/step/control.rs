//! control: every AUV's command from the control law, toward its goal, from what it knows. With
//! commands given from outside (a policy's) the law is not evaluated: they take its place.

use super::guide::goals;
use super::{Percepts, Work};
use crate::dynamics::heading_of;
use crate::metrics::Metrics;
use crate::neighbors::Neighbours;
use crate::obstacles::Obstacle;
use crate::parallel;
use crate::state::State;
use crate::vector::Vector;
use crate::world::World;

pub(super) fn run<const D: usize>(
    w: &World<D>,
    s: &mut State<D>,
    x: &mut Work<D>,
    _: &mut Metrics,
) {
    if x.given {
        return;
    }
    let seen = Percepts::from_parts(&s.q, &s.p, &s.navigation, s.links.is_some(), x);
    let obstacles = &s.obstacles;
    let t = s.step as f64 * w.dt;
    if let (Some(f), Some(law)) = (&s.formation, &w.formation) {
        // The formation's law beside the obstacle terms, each AUV toward its slot.
        let slots = f.slots();
        parallel::for_each_mut(&mut s.u, 64, |i, ui| {
            let (q, p) = (seen.q[i], seen.p[i]);
            let drift = w
                .current
                .as_ref()
                .map_or(Vector::ZERO, |c| c.velocity(q, t));
            let agent = law
                .obstacle_law
                .agent(
                    q,
                    p,
                    slots[i],
                    obstacles,
                    w.obstacles.near(q),
                    seen.neighbourhood(i),
                )
                .in_water(w.current.as_ref(), t);
            let heading = heading_of(&s.heading, &s.body, i);
            *ui = f.command(law, i, seen.q, seen.p, seen.lists, drift, heading)
                + law.obstacle_law.eval(&agent);
        });
        return;
    }
    let goals = goals(&s.escape, &s.guidance, &s.goals);
    let settling = s.guidance.as_ref().map(|g| g.settling());
    parallel::for_each_mut(&mut s.u, 64, |i, ui| {
        let formation = !settling.is_some_and(|f| f[i]);
        *ui = one(w, obstacles, &seen, i, goals[i], t, formation);
    });
}

/// AUV i's command (m/s²) from the law, toward `goal` (m), among the obstacles where they are, at time
/// `t` (s); without its formation term unless `formation`.
#[inline(always)]
pub(super) fn one<const D: usize>(
    w: &World<D>,
    obstacles: &[Obstacle<D>],
    seen: &Percepts<'_, D>,
    i: usize,
    goal: Vector<D>,
    t: f64,
    formation: bool,
) -> Vector<D> {
    let (q, p) = (seen.q[i], seen.p[i]);
    let near = w.obstacles.near(q);
    let agent = w
        .law
        .agent(q, p, goal, obstacles, near, seen.neighbourhood(i))
        .in_water(w.current.as_ref(), t);
    if formation {
        w.law.eval(&agent)
    } else {
        w.law.eval_without_formation(&agent)
    }
}

/// The commands (m/s²) of a swarm at positions `q` (m) and velocities `p` (m/s) that knows the truth,
/// among the obstacles posed as `obstacles`, each toward its own goal, through the safety filter: the
/// control and filter stages for states given from outside (a vehicle loop, without simulating), with
/// `lists` the neighbour lists for `q`; each vehicle heading along its velocity, in the world's current at
/// t = 0 s.
pub fn decide_swarm<const D: usize>(
    w: &World<D>,
    obstacles: &[Obstacle<D>],
    q: &[Vector<D>],
    p: &[Vector<D>],
    lists: &Neighbours,
) -> Vec<Vector<D>> {
    let seen = Percepts::truth(q, p, lists, None);
    let goals = w.goals_of(q.len());
    let water = super::filter::Water {
        current: w.current.as_ref(),
        t: 0.0,
    };
    let mut u = vec![Vector::ZERO; q.len()];
    let ring = super::filter::ring(w, q.len());
    parallel::for_each_mut_init(&mut u, 64, Vec::new, |constraints, i, ui| {
        let wanted = one(w, obstacles, &seen, i, goals[i], 0.0, true);
        let (rest, loiter) = super::filter::arrival(w, ring.as_ref(), q[i], goals[i], i, 0.0);
        let own = super::filter::Command {
            velocity: None,
            heading: p[i].0[1].atan2(p[i].0[0]),
            rest,
            loiter,
        };
        *ui = super::filter::one(w, obstacles, &seen, water, own, &[], i, wanted, constraints).0;
    });
    u
}
