//! The mutable data of a simulation, beside its immutable [`crate::World`]: the swarm's state, the step
//! count, where the obstacles are, and the memory of the layers that have one (escapes, guidance, acoustic
//! links, navigation estimates).

use crate::acoustic::Acoustic;
use crate::dynamics::Body;
use crate::error::{Error, Result};
use crate::escape::Escape;
use crate::formation::Formation;
use crate::guard::Divergence;
use crate::navigation::Navigation;
use crate::obstacles::Obstacle;
use crate::planning::{assign, Guidance, Setting};
use crate::stall::Stalls;
use crate::vector::Vector;
use crate::world::World;

/// Everything a step changes.
#[derive(Clone, Debug)]
pub struct State<const D: usize> {
    /// Steps taken; the time is step × dt (not an accumulated sum, so it does not drift).
    pub step: u64,
    /// Positions (m), one per agent.
    pub q: Vec<Vector<D>>,
    /// Velocities through the water (m/s), one per agent.
    pub p: Vec<Vector<D>>,
    /// The controls (m/s²) computed at this state: what the next step applies.
    pub u: Vec<Vector<D>>,
    /// Headings (rad, in [−π, π)) of surge-yaw vehicles; empty for the double integrator.
    pub heading: Vec<f64>,
    /// Attitude, body velocities, propeller and fins, and autopilot memory of REMUS 100 vehicles (in
    /// Fossen's z-down frame; q and p stay the world's); empty for the other models.
    pub body: Vec<Body>,
    /// Each agent's own goal (m): where its target terms pull when nothing else guides it, and where it
    /// arrives; the target for every agent unless the agents have their own.
    pub goals: Vec<Vector<D>>,
    /// Every obstacle where it is at this step.
    pub obstacles: Vec<Obstacle<D>>,
    /// Stall detection and escape, when the world has it.
    pub escape: Option<Escape<D>>,
    /// Global guidance (the plan in force and each AUV's goal), when the world has it.
    pub guidance: Option<Guidance<D>>,
    /// The acoustic links (messages in flight, what each AUV last heard), when the world has them.
    pub links: Option<Acoustic<D>>,
    /// Each AUV's estimate of its own state and the bound on its error, with drifting navigation.
    pub navigation: Option<Navigation<D>>,
    /// Every AUV's watch for stalls.
    pub stalls: Stalls<D>,
    /// The formation's reference point and slots, when the world keeps one.
    pub formation: Option<Formation<D>>,
    /// Set when the numeric guard stopped the run: the state is not advanced further.
    pub divergence: Option<Divergence>,
}

/// Positions and velocities as vectors from flat (N·D,) row-major values, N of each.
pub fn state_vectors<const D: usize>(
    q: &[f64],
    p: &[f64],
) -> Result<(Vec<Vector<D>>, Vec<Vector<D>>)> {
    if q.len() % D != 0 || q.len() != p.len() {
        return Err(Error::Shape(format!(
            "positions ({}) and velocities ({}) must both hold N×{D} values",
            q.len(),
            p.len()
        )));
    }
    let q = q.chunks_exact(D).map(Vector::from_slice).collect();
    let p = p.chunks_exact(D).map(Vector::from_slice).collect();
    Ok((q, p))
}

impl<const D: usize> State<D> {
    /// The state at step 0 of a world from positions `q` (m) and velocities `p` (m/s), flat (N·D,), checked;
    /// with guidance, planned from the obstacles where they are at the start.
    pub fn start(world: &World<D>, q: &[f64], p: &[f64]) -> Result<Self> {
        let (q, p) = state_vectors::<D>(q, p)?;
        world.check_state(&q, &p)?;
        let n = q.len();
        let target = world.law.target();
        let obstacles = world.obstacles_at(0.0);
        let mut goals = world.goals_of(n);
        let law = world.flyability();
        let mut guidance = match &world.guidance {
            Some(spec) => {
                let setting = Setting {
                    spec,
                    obstacles: &obstacles,
                    law,
                    safe_radius: world.safe_radius,
                    range: world.interaction_range,
                    moving: world.has_moving_obstacles(),
                    dt: world.dt,
                };
                Some(Guidance::new(&setting, &q, &goals)?)
            }
            None => None,
        };
        if world.assign_goals {
            let order = match &guidance {
                Some(g) => assign(&q, &goals, |a, b| g.way_length(a, b))?,
                None => assign(&q, &goals, |a, b| (a - b).norm())?,
            };
            goals = order.iter().map(|&j| goals[j]).collect();
            if let Some(g) = &mut guidance {
                g.reassign(&goals, &obstacles, law.as_ref());
            }
        }
        let (heading, body) = world.vehicle.initial_state(&q, &p, target)?;
        let navigation = world
            .navigation
            .as_ref()
            .map(|spec| Navigation::new(spec, &q, &p, world.dt))
            .transpose()?;
        let formation = world
            .formation
            .as_ref()
            .map(|f| match world.planned.get().filter(|(at, _)| *at == q) {
                // Its legs planned when its start was checked.
                Some((_, planned)) => Ok(planned.clone()),
                None => Formation::new(f, &q, target, world.dt, &obstacles),
            })
            .transpose()?;
        if let (Some(f), Some(law)) = (&formation, &world.formation) {
            f.final_slots(law.spec.leader, &mut goals);
        }
        Ok(State {
            formation,
            stalls: Stalls::new(&world.stall, &q, world.dt),
            navigation,
            step: 0,
            heading,
            body,
            u: vec![Vector::ZERO; n],
            goals: goals.clone(),
            q,
            p,
            obstacles,
            guidance,
            escape: world
                .escape
                .as_ref()
                .map(|e| Escape::new(e, goals.clone()))
                .transpose()?,
            links: world
                .acoustic
                .as_ref()
                .map(|a| Acoustic::new(a, n, world.dt))
                .transpose()?,
            divergence: None,
        })
    }
}
