//! A plan: the grid of a region classified for the required clearance, the navigation field over it,
//! and what the guidance asks of them: each AUV's goal, whether a start has a way, the way drawn.

use super::field::{move_allowed, navigation_field, neighbour_offsets};
use super::flyable::Flyability;
use super::grid::{Grid, BLOCKED, FREE, MARGIN};
use super::spec::{Algorithm, GuidanceSpec};
use crate::error::Result;
use crate::obstacles::Obstacle;
use crate::parallel;
use crate::vector::Vector;

/// How far the law may carry a start it cannot fly from before it reaches a cell it can (m).
pub const CARRIED_OUT: f64 = 100.0;

/// The planning region, the field over it and what it was planned for.
#[derive(Clone, Debug)]
pub struct Plan<const D: usize> {
    pub grid: Grid<D>,
    /// T (m) per cell: the length of the way from its centre to the safe area; ∞ where there is none.
    pub cost: Vec<f64>,
    /// Per cell, what an AUV in it steers by (see [`Plan::steering`]): one read per AUV and step.
    pub steer: Vec<[f32; D]>,
    pub target: Vector<D>,
    pub safe_radius: f64,
    pub clearance: f64,
    pub algorithm: Algorithm,
    /// With ways kept to where the law can fly: the largest push-to-pull ratio a way passes, and how
    /// many cells the law could not fly (see [`super::flyable`]).
    pub push_ratio: Option<f64>,
    pub strained_cells: usize,
    /// Passages closed since the first plan, where AUVs stalled: balls (centre, radius; m) whose cells
    /// are blocked.
    pub closures: Vec<(Vector<D>, f64)>,
    /// Wall-clock time the grid and the field took (s): a measure, never an input of the run.
    pub planning_time: f64,
}

/// Why a start has no way.
#[derive(Clone, Debug, PartialEq)]
pub enum NoWay {
    OutsideRegion,
    NoWay,
    TargetBlocked,
    /// At rest at its start, the obstacles' push holds the AUV from every way the law can fly.
    HeldBack,
}

impl NoWay {
    /// Why, in words (the clearance the way keeps is said once, by whoever reports the plan).
    pub fn describe(&self) -> String {
        match self {
            NoWay::OutsideRegion => "starts outside the planning region (guidance.bounds)".into(),
            NoWay::NoWay => "has no way to the target's safe area".into(),
            NoWay::TargetBlocked => {
                "cannot arrive: no point of the target's safe area keeps the clearance".into()
            }
            NoWay::HeldBack => {
                "starts where the obstacles push it harder than the target pulls, and the \
                                law at rest there does not carry it to a way it can fly"
                    .into()
            }
        }
    }
}

/// The region a plan covers: `bounds` if given, else the box around `points`, the safe area and every
/// bounded obstacle, padded.
pub fn region<const D: usize>(
    spec: &GuidanceSpec,
    obstacles: &[Obstacle<D>],
    points: &[Vector<D>],
    target: Vector<D>,
    safe_radius: f64,
) -> (Vector<D>, Vector<D>) {
    if let Some(b) = &spec.bounds {
        return (Vector::from_slice(&b[0]), Vector::from_slice(&b[1]));
    }
    let mut lo = target - Vector([safe_radius; D]);
    let mut hi = target + Vector([safe_radius; D]);
    let boxes = points
        .iter()
        .map(|&q| (q, q))
        .chain(obstacles.iter().filter_map(Obstacle::bounds));
    for (a, b) in boxes {
        for k in 0..D {
            lo.0[k] = lo.0[k].min(a.0[k]);
            hi.0[k] = hi.0[k].max(b.0[k]);
        }
    }
    let pad = Vector([spec.padding + spec.clearance + spec.resolution; D]);
    (lo - pad, hi + pad)
}

/// How many plans (classified grids, with or without their fields) this process has made: what a
/// caller counts to know that work is shared, not done again ([`plans_made`]).
static PLANS_MADE: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);

/// The plans this process has made so far (every first plan, replan and closure; see [`PLANS_MADE`]).
pub fn plans_made() -> u64 {
    PLANS_MADE.load(std::sync::atomic::Ordering::Relaxed)
}

impl<const D: usize> Plan<D> {
    /// Plans over [lo, hi] (m) among the obstacles where they are, for the target (m) and safe radius (m);
    /// with `law`, only through cells where the law can fly.
    pub fn new(
        spec: &GuidanceSpec,
        (lo, hi): (Vector<D>, Vector<D>),
        obstacles: &[Obstacle<D>],
        target: Vector<D>,
        safe_radius: f64,
        law: Option<&Flyability<D>>,
    ) -> Result<Self> {
        Self::with_algorithm(
            spec,
            (lo, hi),
            obstacles,
            (target, safe_radius),
            Some(spec.algorithm),
            law,
        )
    }

    /// As [`Plan::new`], the field computed by `algorithm`; None: the classified grid alone, its field
    /// left unreached (for [`Plan::astar_path`]).
    pub fn with_algorithm(
        spec: &GuidanceSpec,
        (lo, hi): (Vector<D>, Vector<D>),
        obstacles: &[Obstacle<D>],
        (target, safe_radius): (Vector<D>, f64),
        algorithm: Option<Algorithm>,
        law: Option<&Flyability<D>>,
    ) -> Result<Self> {
        let grid = Grid::new(lo, hi, spec.resolution)?;
        let goal = (target, safe_radius, spec.clearance);
        Ok(Self::over(
            grid,
            obstacles,
            goal,
            algorithm.ok_or(spec.algorithm),
            law,
            (&[], &[]),
        ))
    }

    /// Classifies `grid` (its cells all free) for the goal (target, safe radius, clearance; m) and
    /// computes the field over it by `algorithm` (Err: the grid alone, the field unreached, the named
    /// algorithm recorded).
    fn over(
        mut grid: Grid<D>,
        obstacles: &[Obstacle<D>],
        (target, safe_radius, clearance): (Vector<D>, f64, f64),
        algorithm: std::result::Result<Algorithm, Algorithm>,
        law: Option<&Flyability<D>>,
        (previous, closures): (&[bool], &[(Vector<D>, f64)]),
    ) -> Self {
        let clock = std::time::Instant::now();
        PLANS_MADE.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        grid.classify(obstacles, clearance);
        for &(centre, radius) in closures {
            grid.close(centre, radius);
        }
        let mut strained_cells = 0;
        let (cost, steer) = match (algorithm, law) {
            // A replan keeps the cells its first plan took out, where they are still free.
            (Ok(a), _) if !previous.is_empty() => {
                let still: Vec<usize> = (0..grid.len())
                    .filter(|&i| previous[i] && grid.cells[i] == FREE)
                    .collect();
                strained_cells = still.len();
                grid.strain(&still);
                Self::field(&mut grid, target, safe_radius, a)
            }
            (Ok(a), None) => Self::field(&mut grid, target, safe_radius, a),
            (Ok(a), Some(law)) => {
                let field =
                    Self::flyable_field(&mut grid, obstacles, (target, safe_radius), a, law);
                strained_cells = grid.strained.iter().filter(|&&s| s).count();
                field
            }
            (Err(_), _) => (vec![f64::INFINITY; grid.len()], Vec::new()),
        };
        let algorithm = algorithm.unwrap_or_else(|a| a);
        Plan {
            grid,
            cost,
            steer,
            target,
            safe_radius,
            clearance,
            algorithm,
            push_ratio: law.map(|l| l.ratio),
            strained_cells,
            closures: closures.to_vec(),
            planning_time: clock.elapsed().as_secs_f64(),
        }
    }

    /// The field T over `grid` and each cell's steering, its ways kept to where `law` can fly (see
    /// [`super::flyable`]). First the cells the law cannot fly on the field over every cell free by
    /// the clearance are taken out; then, in a second march, each candidate left is tested as the
    /// march reaches it, by the steering it keeps (its upwind neighbours are final then, see
    /// [`navigation_field`]), and taken out there if it fails: no round of marches follows.
    fn flyable_field(
        grid: &mut Grid<D>,
        obstacles: &[Obstacle<D>],
        (target, safe_radius): (Vector<D>, f64),
        algorithm: Algorithm,
        law: &Flyability<D>,
    ) -> (Vec<f64>, Vec<[f32; D]>) {
        let candidates = law.candidates(grid, obstacles, target, safe_radius);
        let field = Self::field(grid, target, safe_radius, algorithm);
        let first = law.against(grid, (&field.0, &field.1), &candidates);
        if first.is_empty() {
            return field;
        }
        drop(field);
        grid.strain(&first);
        // Per cell, its place among the candidates (usize::MAX: none).
        let mut candidate = vec![usize::MAX; grid.len()];
        for (k, &(i, _)) in candidates.iter().enumerate() {
            candidate[i] = k;
        }
        // Each reached cell's steering, as the march reaches it: a free cell's for good.
        let mut raw = vec![[f32::NAN; D]; grid.len()];
        let mut keep = |g: &Grid<D>, cost: &[f64], i: usize| {
            raw[i] = Self::steering(g, cost, i);
            let Some(&found) = candidates.get(candidate[i]) else {
                return true;
            };
            let s = Self::off_crest(g, cost, &raw, i);
            !law.opposes(g, cost, found, s)
        };
        let cost = navigation_field(grid, target, safe_radius, algorithm, Some(&mut keep));
        let steer = Self::steer(grid, &cost, Some(&raw));
        (cost, steer)
    }

    /// The field T over `grid` and each cell's steering (see [`Plan::steering`]).
    fn field(
        grid: &mut Grid<D>,
        target: Vector<D>,
        safe_radius: f64,
        algorithm: Algorithm,
    ) -> (Vec<f64>, Vec<[f32; D]>) {
        let cost = navigation_field(grid, target, safe_radius, algorithm, None);
        let steer = Self::steer(grid, &cost, None);
        (cost, steer)
    }

    /// Each cell's steering in the field T = `cost` over `grid`; `free`: the free cells' upwind
    /// steering, known already.
    fn steer(grid: &Grid<D>, cost: &[f64], free: Option<&[[f32; D]]>) -> Vec<[f32; D]> {
        let steer = parallel::map(grid.len(), 4096, |i| match free {
            Some(known) if grid.cells[i] == FREE => known[i],
            _ => Self::steering(grid, cost, i),
        });
        parallel::map(grid.len(), 4096, |i| Self::off_crest(grid, cost, &steer, i))
    }

    /// The same region and field computed again among the obstacles where they are now. The cells the
    /// first plan found the law cannot fly, by the fixed obstacles' push, stay out where they are free
    /// (the moving obstacles' push between plans is the local law's to meet), and so do the passages
    /// closed.
    pub fn replanned(&self, obstacles: &[Obstacle<D>]) -> Self {
        self.closed(obstacles, &self.closures)
    }

    /// As [`Plan::replanned`], with the passages `closures` (balls: centre, radius; m) closed instead.
    pub fn closed(&self, obstacles: &[Obstacle<D>], closures: &[(Vector<D>, f64)]) -> Self {
        let mut grid = self.grid.clone();
        grid.cells.fill(FREE);
        let previous = std::mem::take(&mut grid.strained);
        let goal = (self.target, self.safe_radius, self.clearance);
        let known = (&previous[..], closures);
        let mut plan = Self::over(grid, obstacles, goal, Ok(self.algorithm), None, known);
        plan.push_ratio = self.push_ratio;
        plan.grid.strained = previous;
        plan
    }

    /// Whether the target's safe area has a free cell.
    pub fn target_open(&self) -> bool {
        self.cost
            .iter()
            .zip(&self.grid.cells)
            .any(|(&t, &c)| c == FREE && t <= self.safe_radius)
    }

    /// The goal for the target terms of an AUV at q (m): the point at distance T along the field's
    /// descent, so the pull has the strength it would have at the way's length and points along the way;
    /// None where the field says nothing (outside the region, in a blocked cell, or with no way). It
    /// reads one precomputed value of q's cell ([`Plan::steer`]): this runs for every AUV every step.
    #[inline]
    pub fn goal(&self, q: Vector<D>) -> Option<Vector<D>> {
        self.goal_by(q, *self.steer.get(self.grid.locate(q)?)?)
    }

    /// The goal of an AUV at q (m) steering by `s`, its cell's steering (see [`Plan::goal`]).
    #[inline]
    pub fn goal_by(&self, q: Vector<D>, s: [f32; D]) -> Option<Vector<D>> {
        if s[0].is_nan() {
            None
        } else if s[0].is_infinite() {
            Some(self.target)
        } else {
            Some(q + Vector(s.map(f64::from)))
        }
    }

    /// Cell i's upwind neighbours: along each axis, the smaller face neighbour if it is below T (a free
    /// cell reads only free neighbours), with its side (−1 or 1).
    fn upwind(grid: &Grid<D>, cost: &[f64], i: usize) -> [Option<(usize, f64)>; D] {
        let (class, t, c) = (grid.cells[i], cost[i], grid.coords(i));
        std::array::from_fn(|k| {
            let mut best: Option<(usize, f64)> = None;
            for dir in [-1i8, 1] {
                if let Some(j) = grid.face_at(i, c, k, dir) {
                    let lower = best.map_or(t, |(b, _)| cost[b]);
                    if grid.cells[j] <= class && cost[j] < lower {
                        best = Some((j, dir as f64));
                    }
                }
            }
            best
        })
    }

    /// Cell i's steering: the descent's unit vector times T (m), as f32; [∞, …] where the descent
    /// vanishes (the target), [NaN, …] where the field says nothing. The descent is the upwind gradient.
    fn steering(grid: &Grid<D>, cost: &[f64], i: usize) -> [f32; D] {
        let t = cost[i];
        if grid.cells[i] == BLOCKED || !t.is_finite() {
            return [f32::NAN; D];
        }
        let mut descent = Vector::ZERO;
        for (k, up) in Self::upwind(grid, cost, i).into_iter().enumerate() {
            if let Some((j, side)) = up {
                descent.0[k] = side * (t - cost[j]);
            }
        }
        let norm = descent.norm();
        if norm == 0.0 {
            return [f32::INFINITY; D];
        }
        (descent * (t / norm)).0.map(|x| x as f32)
    }

    /// Cell i's steering on a crest of the field. Where two ways meet (behind an obstacle passed on either
    /// side) the upwind neighbours along two axes can lie on different ways, and the upwind gradient
    /// averages them into a direction along the crest, which leads into the obstacle. There (upwind
    /// neighbours' descents more than 60° apart) the cell takes the descent of its lowest upwind
    /// neighbour (the lower index on a tie): one of the ways.
    fn off_crest(grid: &Grid<D>, cost: &[f64], steer: &[[f32; D]], i: usize) -> [f32; D] {
        let s = steer[i];
        if !s[0].is_finite() {
            return s;
        }
        let unit = |a: &[f32; D]| {
            let n = a.iter().map(|x| x * x).sum::<f32>().sqrt();
            a.map(|x| x / n)
        };
        let ups: Vec<usize> = Self::upwind(grid, cost, i)
            .into_iter()
            .flatten()
            .map(|(j, _)| j)
            .filter(|&j| steer[j][0].is_finite())
            .collect();
        let crest = ups.iter().enumerate().any(|(a, &ja)| {
            ups[a + 1..].iter().any(|&jb| {
                let (u, v) = (unit(&steer[ja]), unit(&steer[jb]));
                (0..D).map(|k| u[k] * v[k]).sum::<f32>() < 0.5
            })
        });
        if !crest {
            return s;
        }
        let Some(&best) = ups
            .iter()
            .min_by(|&&a, &&b| cost[a].total_cmp(&cost[b]).then(a.cmp(&b)))
        else {
            return s;
        };
        let t = cost[i] as f32;
        unit(&steer[best]).map(|x| x * t)
    }

    /// Per cell, whether it lies within `range` (m, Chebyshev) of a cell whose steering parts from a
    /// neighbouring cell's by more than a right angle (a ridge of the field, where two ways part, and the
    /// target's surroundings): only there can two AUVs within `range` of each other steer apart.
    pub fn parting_zone(&self, range: f64) -> Vec<bool> {
        let g = &self.grid;
        let offsets: Vec<[i8; D]> = neighbour_offsets::<D>()
            .into_iter()
            .map(|(o, _)| o)
            .collect();
        let steers = |s: &[f32; D]| s[0].is_finite();
        let mut zone = parallel::map(g.len(), 4096, |i| {
            let a = &self.steer[i];
            steers(a)
                && g.around(i, &offsets).any(|j| {
                    let b = &self.steer[j];
                    steers(b) && (0..D).map(|k| a[k] * b[k]).sum::<f32>() < 0.0
                })
        });
        // Widened by `range` along each axis in turn (a box: the Chebyshev ball).
        let reach = (range / g.h).ceil() as usize + 1;
        let mut gap = vec![usize::MAX; g.len()];
        for axis in 0..D {
            let (stride, m) = (g.stride(axis), g.size[axis]);
            // One line from each cell whose coordinate along `axis` is 0.
            let starts = (0..g.len() / (stride * m))
                .flat_map(|outer| (0..stride).map(move |inner| outer * stride * m + inner));
            for start in starts {
                for backward in [false, true] {
                    let mut since = usize::MAX;
                    for k in 0..m {
                        let i = start + stride * if backward { m - 1 - k } else { k };
                        since = if zone[i] { 0 } else { since.saturating_add(1) };
                        gap[i] = gap[i].min(since);
                    }
                }
            }
            for (z, &d) in zone.iter_mut().zip(&gap) {
                *z = d <= reach;
            }
            gap.fill(usize::MAX);
        }
        zone
    }

    /// The cell to start from at q: its own, or for a blocked one its lowest neighbour that is not.
    fn start_cell(&self, q: Vector<D>) -> Option<usize> {
        let g = &self.grid;
        let i = g.locate(q)?;
        if g.cells[i] != BLOCKED {
            return Some(i);
        }
        neighbour_offsets::<D>()
            .into_iter()
            .filter_map(|(o, _)| g.shifted(i, o))
            .filter(|&j| g.cells[j] != BLOCKED && self.cost[j].is_finite())
            .min_by(|&a, &b| self.cost[a].total_cmp(&self.cost[b]))
    }

    /// The next cell of the way down the field from cell i: its lowest neighbour within its class (a free
    /// cell moves to free ones), without cutting a corner; None at a minimum.
    fn descend(&self, i: usize) -> Option<usize> {
        let class = self.grid.cells[i];
        neighbour_offsets::<D>()
            .into_iter()
            .filter_map(|(o, _)| move_allowed(&self.grid, i, o, class))
            .filter(|&j| self.cost[j] < self.cost[i])
            .min_by(|&a, &b| self.cost[a].total_cmp(&self.cost[b]))
    }

    /// Whether an AUV starting at q has a way: a reached cell and, from the margin, a short way out
    /// into free water (at most c plus two cell diagonals of margin). With `law` (the plan's, and the
    /// obstacles it was made among), a start the law cannot fly from must be carried out by the law
    /// itself (see [`Flyability::carries_out`]), within [`CARRIED_OUT`] m.
    pub fn reach(
        &self,
        q: Vector<D>,
        law: Option<(&Flyability<D>, &[Obstacle<D>])>,
    ) -> std::result::Result<(), NoWay> {
        if !self.target_open() {
            return Err(NoWay::TargetBlocked);
        }
        let g = &self.grid;
        g.locate(q).ok_or(NoWay::OutsideRegion)?;
        let mut i = self.start_cell(q).ok_or(NoWay::NoWay)?;
        if !self.cost[i].is_finite() {
            return Err(NoWay::NoWay);
        }
        let allowed = self.clearance + 4.0 * g.half_diagonal() + g.h;
        if let Some((law, obstacles)) = law.filter(|_| !g.strained.is_empty()) {
            // A start in a blocked cell (docked against an obstacle) is carried from the cell it starts
            // into, where the field says where to go.
            let from = if g.locate(q) == Some(i) {
                q
            } else {
                g.centre(i)
            };
            let carried = g.cells[i] == FREE
                || law.carries_out(g, obstacles, from, |x| self.goal(x), (CARRIED_OUT, allowed));
            return if carried {
                Ok(())
            } else {
                Err(NoWay::HeldBack)
            };
        }
        let mut walked = 0.0;
        while g.cells[i] == MARGIN {
            let j = self.descend(i).ok_or(NoWay::NoWay)?;
            walked += (g.centre(j) - g.centre(i)).norm();
            if walked > allowed {
                return Err(NoWay::NoWay);
            }
            i = j;
        }
        Ok(())
    }

    /// The way from q (m) to the target, down the field and pulled taut (each corner kept only where the
    /// straight line would leave the cells its ends allow): points (m), from q to the target, or None
    /// without a way.
    pub fn path(&self, q: Vector<D>) -> Option<Vec<Vector<D>>> {
        if !self.target_open() {
            return None;
        }
        let mut cells = vec![self.start_cell(q).filter(|&i| self.cost[i].is_finite())?];
        let limit = self.grid.len();
        while (self.grid.centre(*cells.last()?) - self.target).norm() > self.safe_radius {
            let next = self.descend(*cells.last()?)?;
            cells.push(next);
            if cells.len() > limit {
                return None;
            }
        }
        Some(self.taut(q, &cells))
    }

    /// The points q, the centres of `cells`, the target, pulled taut.
    pub fn taut(&self, q: Vector<D>, cells: &[usize]) -> Vec<Vector<D>> {
        let g = &self.grid;
        let mut points: Vec<(Vector<D>, u8)> =
            vec![(q, g.locate(q).map_or(MARGIN, |i| g.cells[i]))];
        points.extend(cells.iter().map(|&i| (g.centre(i), g.cells[i])));
        let last = points.last().map_or(q, |p| p.0);
        if g.segment_clear(last, self.target, FREE) {
            points.push((self.target, FREE));
        }
        let clear = |a: (Vector<D>, u8), b: (Vector<D>, u8)| {
            g.segment_clear(a.0, b.0, a.1.max(b.1).clamp(FREE, MARGIN))
        };
        let mut out = vec![points[0].0];
        let mut anchor = 0;
        for j in 2..points.len() {
            if !clear(points[anchor], points[j]) {
                anchor = j - 1;
                out.push(points[anchor].0);
            }
        }
        if points.len() > 1 {
            out.push(points[points.len() - 1].0);
        }
        out
    }

    /// A* (the `pathfinding` crate) over the free cells' grid graph (3^D − 1 neighbours, no corner cut)
    /// from q to the safe area, pulled taut like [`Plan::path`]: the single-path planner the field is
    /// measured against. None without a way.
    pub fn astar_path(&self, q: Vector<D>) -> Option<Vec<Vector<D>>> {
        let g = &self.grid;
        let start = g.locate(q).filter(|&i| g.cells[i] == FREE)?;
        // Integer costs (µ-cells) for the crate's Ord bound; the heuristic never exceeds the true cost.
        const SCALE: f64 = 1e6;
        let offsets: Vec<([i8; D], u64)> = neighbour_offsets::<D>()
            .into_iter()
            .map(|(o, len)| (o, (len * SCALE).round() as u64))
            .collect();
        let inv_h = 1.0 / g.h;
        let (cells, _) = pathfinding::directed::astar::astar(
            &start,
            |&i| {
                offsets
                    .iter()
                    .filter_map(move |&(o, c)| move_allowed(g, i, o, FREE).map(|j| (j, c)))
                    .collect::<Vec<_>>()
            },
            |&i| {
                let d = ((g.centre(i) - self.target).norm() - self.safe_radius).max(0.0);
                (d * inv_h * SCALE * (1.0 - 1e-9)).floor() as u64
            },
            |&i| (g.centre(i) - self.target).norm() <= self.safe_radius,
        )?;
        Some(self.taut(q, &cells))
    }
}

/// Length of a polyline (m).
pub fn length<const D: usize>(points: &[Vector<D>]) -> f64 {
    points.windows(2).map(|w| (w[1] - w[0]).norm()).sum()
}
