//! filter: with a safety filter, every AUV's command replaced by the closest one that keeps its
//! barriers (see [`crate::safety`]), from what it knows of its neighbours and the obstacles near it,
//! over the ground (each velocity through the water plus the current where it is); the measures count
//! what it changed.

use super::{Percepts, Work};
use crate::current::Current;
use crate::dynamics::{filter_velocities, heading_of, Vehicle};
use crate::lp::HalfSpace;
use crate::metrics::Metrics;
use crate::obstacles::Obstacle;
use crate::parallel;
use crate::safety::{Intervention, Own, Ring, Seen};
use crate::state::State;
use crate::vector::Vector;
use crate::world::World;

pub(super) fn run<const D: usize>(
    w: &World<D>,
    s: &mut State<D>,
    x: &mut Work<D>,
    m: &mut Metrics,
) {
    if w.filter.is_none() {
        return;
    }
    let mut interventions = std::mem::take(&mut x.interventions);
    // A vehicle whose guidance follows the command (a REMUS) is reckoned by its reference.
    let (mut moving, mut commanded) = std::mem::take(&mut x.filter_velocities);
    let (p, command) = filter_velocities(&w.vehicle, &s.p, &s.body, &mut moving, &mut commanded);
    let seen = Percepts::from_parts(&s.q, p, &s.navigation, s.links.is_some(), x);
    let obstacles = &s.obstacles;
    let water = Water {
        current: w.current.as_ref(),
        t: s.step as f64 * w.dt,
    };
    let (heading, body) = (&s.heading, &s.body);
    // With drifting navigation the filter reckons from each AUV's estimate.
    let s_nav_free = s.navigation.is_none();
    // A REMUS's neighbours are reckoned along their references' headings too (see `Percepts::seen`).
    let turning: &[Vector<D>] = if s_nav_free && matches!(w.vehicle, Vehicle::Remus100(_)) {
        command
    } else {
        &[]
    };
    let (s_q, goals, ring) = (&s.q, &s.goals, ring(w, s.q.len()));
    parallel::for_each_pair_mut_init(
        &mut s.u,
        &mut interventions,
        64,
        Vec::new,
        |constraints, i, ui, what| {
            let psi = heading_of(heading, body, i);
            let (rest, loiter) = arrival(w, ring.as_ref(), s_q[i], goals[i], i, water.t);
            let own = Command {
                velocity: (s_nav_free && !command.is_empty()).then(|| command[i]),
                heading: psi,
                rest,
                loiter,
            };
            (*ui, *what) = one(
                w,
                obstacles,
                &seen,
                water,
                own,
                turning,
                i,
                *ui,
                constraints,
            );
        },
    );
    m.observe_filter(&interventions);
    x.interventions = interventions;
    x.filter_velocities = (moving, commanded);
}

/// What an AUV's command acts on: the velocity it changes (m/s, through the water; None: the one it
/// is seen moving at) and its heading (rad), and how far it is from where it must be able to stop.
#[derive(Clone, Copy)]
pub(super) struct Command<const D: usize> {
    pub velocity: Option<Vector<D>>,
    pub heading: f64,
    /// How far (m) it is from where it must be able to stop near its goal (see [`resting`]).
    pub rest: f64,
    /// The velocity over the ground it loiters at, once arrived, when it cannot rest.
    pub loiter: Option<Vector<D>>,
}

/// How far (m) from where it must be able to stop a vehicle that holds is, at distance `d` (m) from its
/// goal: a vehicle that turns on the spot, its goal itself (the law places it about the goal, its
/// neighbours pushing it in; braked to rest at the edge of a resting region, the first to arrive stayed
/// there and the formation held the others outside the safe area); one that cannot rest (where its
/// ring does not fit), the edge of the target's settling region or half its safe area, whichever is
/// larger.
pub(super) fn resting<const D: usize>(w: &World<D>, d: f64) -> f64 {
    if w.filter.as_ref().is_some_and(|f| f.rests_anywhere()) {
        d
    } else {
        d - w.law.settle_radius().max(0.5 * w.safe_radius)
    }
}

/// The ring on which a swarm of `count` vehicles that cannot rest loiters once arrived (see [`Ring`]).
pub(super) fn ring<const D: usize>(w: &World<D>, count: usize) -> Option<Ring> {
    // The current at the target at the start: the ring's speed never changes, so its slots keep their
    // spacing.
    let drift = w
        .current
        .as_ref()
        .map_or(0.0, |c| c.velocity(w.law.target(), 0.0).norm());
    w.filter.as_ref()?.ring(count, w.safe_radius, drift)
}

/// How far an AUV at `q` (m) is from where it must be able to stop near its `goal` ([`resting`]), and, with a `ring`, the
/// velocity it loiters at there: once within the safe area it flies its slot on the ring; on its way
/// there it is not slowed to a rest (the distance is then +∞).
pub(super) fn arrival<const D: usize>(
    w: &World<D>,
    ring: Option<&Ring>,
    q: Vector<D>,
    goal: Vector<D>,
    i: usize,
    t: f64,
) -> (f64, Option<Vector<D>>) {
    if w.formation.as_ref().is_some_and(|f| f.flies_on()) {
        // A torpedo formation flies on past its last waypoint, its AUVs keeping their slots: none
        // rests or loiters on the ring there (it would leave its slot, and the ring's AUVs meet the
        // formation's).
        return (f64::INFINITY, None);
    }
    let d = (q - goal).norm();
    match ring {
        Some(r) if d <= w.safe_radius => {
            // No slower than the ring itself (in a current it runs faster than the cruise speed).
            let most = w
                .filter
                .as_ref()
                .map_or(r.speed, |f| f.cruise_speed().max(r.speed));
            (0.0, Some(r.aim(goal, q, i, t, most)))
        }
        Some(_) => (f64::INFINITY, None),
        None => (resting(w, d), None),
    }
}

/// The water at one instant: the current (None in still water) at time `t` (s).
#[derive(Clone, Copy)]
pub(super) struct Water<'a, const D: usize> {
    pub current: Option<&'a Current<D>>,
    pub t: f64,
}

impl<const D: usize> Water<'_, D> {
    /// The current (m/s) at `q` (m).
    fn at(&self, q: Vector<D>) -> Vector<D> {
        self.current.map_or(Vector::ZERO, |c| c.velocity(q, self.t))
    }

    /// A neighbour's velocity over the ground.
    fn over_ground(&self, mut j: Seen<D>) -> Seen<D> {
        if self.current.is_some() {
            j.p += self.at(j.q);
        }
        j
    }
}

/// AUV i's command `wanted` (m/s²) through the world's filter (itself without one), acting on `own`,
/// in `water`; `constraints` a buffer the caller reuses.
#[allow(clippy::too_many_arguments)]
#[inline]
pub(super) fn one<const D: usize>(
    w: &World<D>,
    obstacles: &[Obstacle<D>],
    seen: &Percepts<'_, D>,
    water: Water<'_, D>,
    own: Command<D>,
    turning: &[Vector<D>],
    i: usize,
    wanted: Vector<D>,
    constraints: &mut Vec<HalfSpace<D>>,
) -> (Vector<D>, Intervention) {
    let Some(filter) = &w.filter else {
        return (wanted, Intervention::None);
    };
    let me = Own {
        q: seen.q[i],
        p: seen.p[i],
        command: own.velocity.unwrap_or(seen.p[i]),
        drift: water.at(seen.q[i]),
        heading: own.heading,
        uncertainty: seen.uncertainty(i),
        rest: own.rest,
        loiter: own.loiter,
    };
    let near = w
        .obstacles
        .near(me.q)
        .iter()
        .map(|&k| &obstacles[k as usize]);
    let neighbours = seen.seen(i, turning).map(|j| water.over_ground(j));
    filter.filter(&me, wanted, neighbours, near, constraints)
}

/// One vehicle alone (decentralised form): its command (m/s²) at `q`, `p` (m, m/s through the water)
/// toward the target from the neighbour states it knows, `neighbour_q`, `neighbour_p` (any order; those
/// beyond range are ignored), among the obstacles posed as `obstacles`, through the safety filter if
/// there is one, in the world's current at t = 0 s. Equal to the centralised result when the
/// neighbours are listed in increasing index order (a torpedo-shaped vehicle heading along `p`).
pub fn decide_one<const D: usize>(
    w: &World<D>,
    obstacles: &[Obstacle<D>],
    q: Vector<D>,
    p: Vector<D>,
    neighbour_q: &[Vector<D>],
    neighbour_p: &[Vector<D>],
) -> (Vector<D>, Intervention) {
    let near = w.obstacles.near(q);
    let known = crate::control::Neighbourhood::Listed {
        q: neighbour_q,
        p: neighbour_p,
    };
    let wanted = w
        .law
        .eval(&w.law.agent(q, p, w.law.target(), obstacles, near, known));
    let Some(filter) = &w.filter else {
        return (wanted, Intervention::None);
    };
    let water = Water {
        current: w.current.as_ref(),
        t: 0.0,
    };
    let me = Own {
        q,
        p,
        command: p,
        drift: water.at(q),
        heading: p.0[1].atan2(p.0[0]),
        uncertainty: 0.0,
        // Alone it knows no slot of its own: a vehicle that cannot rest is not slowed to a rest.
        rest: if ring(w, 1 + neighbour_q.len()).is_some() {
            f64::INFINITY
        } else {
            resting(w, (q - w.law.target()).norm())
        },
        loiter: None,
    };
    let seen = neighbour_q.iter().zip(neighbour_p).map(|(&q, &p)| {
        water.over_ground(Seen {
            q,
            p,
            uncertainty: 0.0,
        })
    });
    let near = near.iter().map(|&k| &obstacles[k as usize]);
    filter.filter(&me, wanted, seen, near, &mut Vec::new())
}
