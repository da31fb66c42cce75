//! Where the control law can fly a way (docs/planning.md, "Ways the law can fly").
//!
//! An AUV steered along the field feels the target terms' pull toward a goal T metres ahead, along the
//! field's descent d̂, and the obstacle terms' push. At rest and alone (the state in which a stalled AUV
//! is found) the push is the law evaluated with the goal ahead and behind, averaged, and the pull half
//! their difference: the law's own terms answer, whatever they are. Where the push against the way is
//! at most a fraction `ratio` < 1 of the pull, −push·d̂ ≤ ratio·pull, the law makes progress along the
//! way, u·d̂ ≥ (1 − ratio)·pull > 0, so T falls along the motion and no AUV alone can stop there. Where
//! it is larger, the law may hold the AUV still in front of a gap that is wide enough for the clearance.
//!
//! So a plan is made in two marches: the field over the cells free by the clearance, whose free cells
//! where the push opposes the field's descent by more than `ratio`·pull are taken out (they become
//! margin cells, flagged as strained); then a march that tests each free cell left as it reaches it
//! (its T and its steering are final then: they read only cells below it) and takes it out, before any
//! other cell reads it, where it fails, so the field goes round it. Every way of the field passes only
//! where the law makes progress along it, and a passage narrower than what the law can fly is not
//! planned through.

use super::grid::{Grid, FREE, MARGIN};
use crate::control::{Law, Neighbourhood};
use crate::obstacles::{Obstacle, Obstacles};
use crate::parallel;
use crate::vector::Vector;

/// The law and the obstacle index it acts through, with the largest push-to-pull ratio a way may pass.
#[derive(Clone, Copy)]
pub struct Flyability<'a, const D: usize> {
    pub law: &'a Law<D>,
    pub index: &'a Obstacles<D>,
    /// The largest ratio of the obstacle terms' push against the way to the target terms' pull.
    pub ratio: f64,
}

/// A free cell where the push may oppose a way: its index and the push there (m/s²).
pub type Candidate<const D: usize> = (usize, Vector<D>);

impl<'a, const D: usize> Flyability<'a, D> {
    /// The law's command (m/s²) on an AUV at rest at `q` (m), alone, pulled toward `goal` (m), among
    /// the obstacles posed as `obstacles`.
    pub fn at_rest(&self, q: Vector<D>, goal: Vector<D>, obstacles: &[Obstacle<D>]) -> Vector<D> {
        let alone = Neighbourhood::Listed { q: &[], p: &[] };
        let near = self.index.near(q);
        self.law.eval(
            &self
                .law
                .agent(q, Vector::ZERO, goal, obstacles, near, alone),
        )
    }

    /// The target terms' pull (m/s², its magnitude) on an AUV at rest at `q` (m), alone, whose goal lies
    /// `distance` m away, with no obstacle near (the obstacle terms say nothing then).
    pub fn pull(&self, q: Vector<D>, distance: f64) -> f64 {
        self.law.eval(&self.alone(q, distance, &[], &[])).norm()
    }

    /// The fixed obstacles' push (m/s²) on an AUV at rest at `q` (m), alone, whose goal lies `distance` m
    /// away: the law among the obstacles posed as `obstacles` (those that move left out: they pass),
    /// less the law with none.
    pub fn push(&self, q: Vector<D>, distance: f64, obstacles: &[Obstacle<D>]) -> Vector<D> {
        let near = self.index.near(q);
        let fixed: Vec<u32>;
        let near = if self.index.moves() {
            fixed = near
                .iter()
                .copied()
                .filter(|&k| !self.index.models[k as usize].moves())
                .collect();
            &fixed[..]
        } else {
            near
        };
        let with = self.law.eval(&self.alone(q, distance, obstacles, near));
        with - self.law.eval(&self.alone(q, distance, obstacles, &[]))
    }

    /// An AUV at rest at `q` (m), alone, its goal `distance` m away along x, among `obstacles` of which
    /// those listed in `near` act.
    fn alone<'b>(
        &self,
        q: Vector<D>,
        distance: f64,
        obstacles: &'b [Obstacle<D>],
        near: &'b [u32],
    ) -> crate::control::Agent<'b, D> {
        let mut ahead = Vector::ZERO;
        ahead.0[0] = distance.max(f64::MIN_POSITIVE);
        let alone = Neighbourhood::Listed { q: &[], p: &[] };
        self.law
            .agent(q, Vector::ZERO, q + ahead, obstacles, near, alone)
    }

    /// The free cells of `grid` outside the safe area (`safe_radius`, m, around `target`) where the push
    /// is at least `ratio` times the pull at the straight distance to the target, the shortest a way can
    /// be (a pull that grows with the distance is then at least that on any way): only there can the
    /// push oppose a way by more than the ratio. With their push.
    pub fn candidates(
        &self,
        grid: &Grid<D>,
        obstacles: &[Obstacle<D>],
        target: Vector<D>,
        safe_radius: f64,
    ) -> Vec<Candidate<D>> {
        let found = parallel::map(grid.len(), 1024, |i| {
            if grid.cells[i] != FREE {
                return None;
            }
            let q = grid.centre(i);
            let distance = (q - target).norm();
            if distance <= safe_radius {
                return None;
            }
            let push = self.push(q, distance, obstacles);
            (push.norm() >= self.ratio * self.pull(q, distance)).then_some((i, push))
        });
        found.into_iter().flatten().collect()
    }

    /// Whether the candidate's push, if it is still free, opposes its steering `s` (see
    /// [`super::Plan::steering`]) by more than `ratio` times the pull toward a goal T ahead (`cost`: the
    /// field's T).
    pub fn opposes(
        &self,
        grid: &Grid<D>,
        cost: &[f64],
        (i, push): Candidate<D>,
        s: [f32; D],
    ) -> bool {
        if grid.cells[i] != FREE || !s[0].is_finite() {
            return false;
        }
        let descent = Vector(s.map(f64::from));
        let norm = descent.norm();
        if norm == 0.0 {
            return false;
        }
        let pull = self.pull(grid.centre(i), cost[i]);
        -push.dot(descent) / norm > self.ratio * pull
    }

    /// The candidates still free where the push opposes the field's descent by more than `ratio` times
    /// the pull (`steer` and `cost`: the field's steering and T, see [`super::Plan`]): none in a plan
    /// made with this law.
    pub fn against(
        &self,
        grid: &Grid<D>,
        (cost, steer): (&[f64], &[[f32; D]]),
        candidates: &[Candidate<D>],
    ) -> Vec<usize> {
        let out = parallel::map(candidates.len(), 256, |k| {
            let i = candidates[k].0;
            self.opposes(grid, cost, candidates[k], steer[i])
                .then_some(i)
        });
        out.into_iter().flatten().collect()
    }

    /// Whether an AUV at rest at `start` (m), where the field `goal_at` steers it (its goal, m, or None
    /// where the field says nothing), is carried by the law into a free cell of `grid` within `length` m
    /// of motion, without more than `margin_length` m in cells nearer than the clearance: the law's own
    /// answer to whether a start where it cannot fly has a way out. The motion is the law's direction at
    /// rest, followed in steps of half a cell.
    pub fn carries_out(
        &self,
        grid: &Grid<D>,
        obstacles: &[Obstacle<D>],
        start: Vector<D>,
        goal_at: impl Fn(Vector<D>) -> Option<Vector<D>>,
        (length, margin_length): (f64, f64),
    ) -> bool {
        let step = 0.5 * grid.h;
        let (mut q, mut near_length) = (start, 0.0);
        for _ in 0..(length / step).ceil() as usize {
            let Some(i) = grid.locate(q) else {
                return false;
            };
            match grid.cells[i] {
                FREE => return true,
                MARGIN if !grid.strained.get(i).copied().unwrap_or(false) => {
                    near_length += step;
                    if near_length > margin_length {
                        return false;
                    }
                }
                MARGIN => {}
                _ => return false,
            }
            let Some(goal) = goal_at(q) else {
                return false;
            };
            let u = self.at_rest(q, goal, obstacles);
            let norm = u.norm();
            if !(norm > 0.0 && norm.is_finite()) {
                return false;
            }
            q += u * (step / norm);
        }
        false
    }
}
