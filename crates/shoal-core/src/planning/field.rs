//! The navigation field: T(cell), the length of the shortest way (m) from the cell's centre to the
//! target's safe area, computed by fast marching or Dijkstra in two phases.
//!
//! 1. From the free cells in the safe area in sight of the target (T = their distance to it; a cell behind
//!    a wall that cuts through the safe area is not a source) through free cells only:
//!    T is then the length of a way that keeps the clearance c, and a free cell left at T = ∞ has no such
//!    way.
//! 2. From the free cells reached, into the margin cells (slowness [`MARGIN_SLOWNESS`]): an AUV pushed
//!    nearer than c to an obstacle is led back to free water by about the nearest way. Free cells keep
//!    their values, and their guidance reads only free neighbours, so no way of phase 2 can lead
//!    through a gap narrower than the clearance.

use super::grid::{Grid, BLOCKED, FREE, MARGIN};
use super::spec::Algorithm;
use crate::vector::Vector;
use std::cmp::{Ordering, Reverse};
use std::collections::BinaryHeap;

/// How much longer a metre in the margin counts than one in free water.
pub const MARGIN_SLOWNESS: f64 = 3.0;

/// A heap key: the value (here a time, in the way's search a distance to the target), then the cell (so
/// ties pop in a fixed order).
#[derive(Clone, Copy, PartialEq)]
pub(super) struct Key(pub(super) f64, pub(super) usize);

impl Eq for Key {}

impl PartialOrd for Key {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for Key {
    fn cmp(&self, other: &Self) -> Ordering {
        self.0.total_cmp(&other.0).then(self.1.cmp(&other.1))
    }
}

/// The 3^D − 1 offsets of a cell's neighbours with their lengths (cells).
pub fn neighbour_offsets<const D: usize>() -> Vec<([i8; D], f64)> {
    let mut out = Vec::new();
    for code in 0..3usize.pow(D as u32) {
        let mut o = [0i8; D];
        let mut c = code;
        for x in o.iter_mut() {
            *x = (c % 3) as i8 - 1;
            c /= 3;
        }
        let n = o.iter().filter(|&&x| x != 0).count();
        if n > 0 {
            out.push((o, (n as f64).sqrt()));
        }
    }
    out
}

/// Whether the move from cell i by `offset` stays on cells of class ≤ `worst`: the target cell and, for
/// a diagonal move, each face neighbour it passes (no corner is cut).
pub fn move_allowed<const D: usize>(
    grid: &Grid<D>,
    i: usize,
    offset: [i8; D],
    worst: u8,
) -> Option<usize> {
    let j = grid.shifted(i, offset)?;
    if grid.cells[j] > worst {
        return None;
    }
    if offset.iter().filter(|&&x| x != 0).count() > 1 {
        for k in 0..D {
            if offset[k] != 0 {
                let f = grid.face(i, k, offset[k])?;
                if grid.cells[f] > worst {
                    return None;
                }
            }
        }
    }
    Some(j)
}

/// A test a free cell must pass as phase 1 reaches it, given the grid and T (final for the cell and
/// every cell below it); a cell it fails is taken out (see [`navigation_field`]).
pub type Keep<'a, const D: usize> = &'a mut dyn FnMut(&Grid<D>, &[f64], usize) -> bool;

/// Computes T over `grid` for the target (m) and its safe radius (m). Returns T (m, ∞ where no way),
/// one value per cell.
///
/// With `keep`, phase 1 puts each free cell to it as the cell is reached (popped: its T and every lower
/// T are final, and no other cell has read it yet): a cell it fails becomes a margin cell, flagged in
/// [`Grid::strained`], before any cell reads it. By fast marching the field is then exactly the one
/// over the grid with those cells margin from the start, in one march (by Dijkstra, a diagonal move
/// made before a cell beside it was taken out stays: that cell still keeps the clearance).
pub fn navigation_field<const D: usize>(
    grid: &mut Grid<D>,
    target: Vector<D>,
    safe_radius: f64,
    algorithm: Algorithm,
    keep: Option<Keep<D>>,
) -> Vec<f64> {
    let n = grid.len();
    let mut cost = vec![f64::INFINITY; n];
    let mut done = vec![false; n];
    // The free cells of the safe area in sight of the target (not those behind a wall through it), or
    // all of them if none is (a target in or by an obstacle).
    let area: Vec<usize> = safe_area_cells(grid, target, safe_radius)
        .into_iter()
        .filter(|&i| grid.cells[i] == FREE)
        .collect();
    let in_sight: Vec<usize> = area
        .iter()
        .copied()
        .filter(|&i| grid.segment_clear(grid.centre(i), target, MARGIN))
        .collect();
    let seeds = if in_sight.is_empty() { area } else { in_sight };
    for &i in &seeds {
        cost[i] = (grid.centre(i) - target).norm();
    }
    let refused = march(
        grid, &mut cost, &mut done, &seeds, FREE, 1.0, algorithm, keep,
    );
    if !refused.is_empty() {
        for &i in &refused {
            cost[i] = f64::INFINITY;
        }
        grid.strain(&refused);
    }
    // Phase 2: from the free cells reached that touch the margin (found from the margin cells, fewer).
    let offsets: Vec<[i8; D]> = neighbour_offsets::<D>()
        .into_iter()
        .map(|(o, _)| o)
        .collect();
    let mut touches = vec![false; n];
    for i in (0..n).filter(|&i| grid.cells[i] == MARGIN) {
        for j in grid.around(i, &offsets) {
            touches[j] |= done[j];
        }
    }
    let seeds: Vec<usize> = (0..n).filter(|&i| touches[i]).collect();
    for &i in &seeds {
        done[i] = false;
    }
    march(
        grid,
        &mut cost,
        &mut done,
        &seeds,
        MARGIN,
        MARGIN_SLOWNESS,
        algorithm,
        None,
    );
    cost
}

/// The cells whose centre lies within the safe area.
pub(super) fn safe_area_cells<const D: usize>(
    grid: &Grid<D>,
    target: Vector<D>,
    safe_radius: f64,
) -> Vec<usize> {
    let (mut a, mut b) = ([0usize; D], [0usize; D]);
    for k in 0..D {
        let lo = ((target.0[k] - safe_radius - grid.lo.0[k]) / grid.h - 0.5).floor();
        let hi = ((target.0[k] + safe_radius - grid.lo.0[k]) / grid.h - 0.5).ceil();
        if hi < 0.0 || lo > (grid.size[k] - 1) as f64 {
            return Vec::new();
        }
        a[k] = lo.max(0.0) as usize;
        b[k] = (hi as usize).min(grid.size[k] - 1);
    }
    let mut out = Vec::new();
    let mut c = a;
    loop {
        let i = grid.index(c);
        if (grid.centre(i) - target).norm() <= safe_radius {
            out.push(i);
        }
        let mut k = 0;
        loop {
            if k == D {
                return out;
            }
            c[k] += 1;
            if c[k] <= b[k] {
                break;
            }
            c[k] = a[k];
            k += 1;
        }
    }
}

/// Marches outward from `seeds` (their T set) over the cells of class `class`, with the given slowness
/// (m of way per m of grid). Cells already `done` are known values that never change; every cell
/// reached is `done` on return, but those `keep` fails as they are reached: they become margin cells
/// (their T left stale) and are returned.
#[allow(clippy::too_many_arguments)]
fn march<const D: usize>(
    grid: &mut Grid<D>,
    cost: &mut [f64],
    done: &mut [bool],
    seeds: &[usize],
    class: u8,
    slowness: f64,
    algorithm: Algorithm,
    mut keep: Option<Keep<D>>,
) -> Vec<usize> {
    let mut refused = Vec::new();
    let mut heap: BinaryHeap<Reverse<Key>> =
        seeds.iter().map(|&i| Reverse(Key(cost[i], i))).collect();
    let offsets = neighbour_offsets::<D>();
    let step = grid.h * slowness;
    while let Some(Reverse(Key(t, i))) = heap.pop() {
        if done[i] || t > cost[i] {
            continue;
        }
        if let Some(keep) = keep.as_mut() {
            if !keep(grid, cost, i) {
                // Its heap entries are stale now (none is below its T), and no cell reads it again.
                grid.cells[i] = MARGIN;
                refused.push(i);
                continue;
            }
        }
        done[i] = true;
        match algorithm {
            Algorithm::FastMarching => {
                let c = grid.coords(i);
                for k in 0..D {
                    for dir in [-1, 1] {
                        let Some(j) = grid.face_at(i, c, k, dir) else {
                            continue;
                        };
                        if done[j] || grid.cells[j] != class {
                            continue;
                        }
                        let mut cj = c;
                        cj[k] = if dir < 0 { c[k] - 1 } else { c[k] + 1 };
                        let t = eikonal(grid, cost, done, (j, cj), step);
                        if t < cost[j] {
                            cost[j] = t;
                            heap.push(Reverse(Key(t, j)));
                        }
                    }
                }
            }
            Algorithm::Dijkstra => {
                // Moves stay on this phase's class, or on free cells (known) in the margin phase.
                for &(o, len) in &offsets {
                    let Some(j) = move_allowed(grid, i, o, class) else {
                        continue;
                    };
                    if done[j] || grid.cells[j] != class {
                        continue;
                    }
                    let t = t + step * len;
                    if t < cost[j] {
                        cost[j] = t;
                        heap.push(Reverse(Key(t, j)));
                    }
                }
            }
        }
    }
    refused
}

/// The first-order upwind solution at cell j (at coordinates c) of Σ_k ((T − a_k)⁺)² = f², with a_k
/// the smaller known value of its two neighbours along axis k and f = h × slowness.
fn eikonal<const D: usize>(
    grid: &Grid<D>,
    cost: &[f64],
    done: &[bool],
    (j, c): (usize, [usize; D]),
    f: f64,
) -> f64 {
    let mut a = [f64::INFINITY; D];
    for (k, ak) in a.iter_mut().enumerate() {
        for dir in [-1, 1] {
            if let Some(m) = grid.face_at(j, c, k, dir) {
                if done[m] && grid.cells[m] != BLOCKED {
                    *ak = ak.min(cost[m]);
                }
            }
        }
    }
    a.sort_by(f64::total_cmp);
    let mut t = a[0] + f;
    let (mut sum, mut squares) = (a[0], a[0] * a[0]);
    for m in 1..D {
        if t <= a[m] {
            break;
        }
        sum += a[m];
        squares += a[m] * a[m];
        let k = (m + 1) as f64;
        let disc = sum * sum - k * (squares - f * f);
        if disc < 0.0 {
            break;
        }
        t = (sum + disc.sqrt()) / k;
    }
    t
}
