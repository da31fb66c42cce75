//! The occupancy grid of a planning region: cubes of side h, each classified from every obstacle's
//! signed distance δ at its centre. With the half-diagonal r = h·√D/2 (δ is 1-Lipschitz, so it changes
//! by at most r within a cell):
//!
//! - **free**: δ ≥ c + r, so every point of the cell keeps the required clearance c;
//! - **margin**: r ≤ δ < c + r, so the cell lies outside every obstacle but nearer than c;
//! - **blocked**: δ < r, so an obstacle may reach into the cell.
//!
//! Two face-adjacent cells that are not blocked are joined by a segment outside every obstacle, and two
//! free cells by one that keeps c (each point of it is within r of one of their centres).

use super::spec::MAX_CELLS;
use crate::error::{Error, Result};
use crate::obstacles::Obstacle;
use crate::parallel;
use crate::vector::Vector;

pub const FREE: u8 = 0;
pub const MARGIN: u8 = 1;
pub const BLOCKED: u8 = 2;

/// A box of cells over a region (m), their classes in `cells`, x fastest.
#[derive(Clone, Debug)]
pub struct Grid<const D: usize> {
    /// The region's lower corner (m).
    pub lo: Vector<D>,
    /// Cell side h (m).
    pub h: f64,
    /// Cells along each axis.
    pub size: [usize; D],
    stride: [usize; D],
    /// FREE, MARGIN or BLOCKED, one per cell.
    pub cells: Vec<u8>,
    /// Per cell, whether it is a margin cell only because the law cannot fly there (see
    /// [`Grid::strain`]); empty until then.
    pub strained: Vec<bool>,
}

impl<const D: usize> Grid<D> {
    /// A grid of free cells over [lo, hi] (m) with cells of side h (m); an error names
    /// `guidance.resolution` when it would exceed [`MAX_CELLS`].
    pub fn new(lo: Vector<D>, hi: Vector<D>, h: f64) -> Result<Self> {
        let size = Self::size_over(lo, hi, h)?;
        let mut stride = [1usize; D];
        for k in 1..D {
            stride[k] = stride[k - 1] * size[k - 1];
        }
        Ok(Grid {
            lo,
            h,
            size,
            stride,
            cells: vec![FREE; size.iter().product()],
            strained: Vec::new(),
        })
    }

    /// Cells along each axis of a grid over [lo, hi] (m) with cells of side h (m), without making it;
    /// an error names `guidance.resolution` when there would be more than [`MAX_CELLS`].
    pub fn size_over(lo: Vector<D>, hi: Vector<D>, h: f64) -> Result<[usize; D]> {
        let mut size = [1usize; D];
        let mut total = 1.0f64;
        for k in 0..D {
            let n = ((hi.0[k] - lo.0[k]) / h).ceil().max(1.0);
            total *= n;
            size[k] = n as usize;
        }
        if total > MAX_CELLS as f64 {
            return Err(Error::invalid(
                "guidance.resolution",
                h,
                format!(
                    "the planning grid over {:?} to {:?} m would have {total:.0} cells, more than \
                     {MAX_CELLS}: use larger cells or smaller guidance.bounds",
                    lo.0, hi.0
                ),
            ));
        }
        Ok(size)
    }

    pub fn len(&self) -> usize {
        self.cells.len()
    }

    pub fn is_empty(&self) -> bool {
        self.cells.is_empty()
    }

    /// Half a cell's diagonal, h·√D/2 (m).
    pub fn half_diagonal(&self) -> f64 {
        0.5 * self.h * (D as f64).sqrt()
    }

    #[inline]
    pub fn coords(&self, i: usize) -> [usize; D] {
        let mut c = [0; D];
        for k in 0..D {
            c[k] = (i / self.stride[k]) % self.size[k];
        }
        c
    }

    #[inline]
    pub fn index(&self, c: [usize; D]) -> usize {
        (0..D).map(|k| c[k] * self.stride[k]).sum()
    }

    /// The centre of cell i (m).
    #[inline]
    pub fn centre(&self, i: usize) -> Vector<D> {
        self.centre_of(self.coords(i))
    }

    #[inline]
    fn centre_of(&self, c: [usize; D]) -> Vector<D> {
        let mut x = self.lo;
        for k in 0..D {
            x.0[k] += (c[k] as f64 + 0.5) * self.h;
        }
        x
    }

    /// Continuous grid coordinates of q (cell units from the lower corner).
    #[inline]
    pub fn grid_coordinates(&self, q: Vector<D>) -> Vector<D> {
        (q - self.lo) * (1.0 / self.h)
    }

    /// The cell holding q, None outside the region.
    #[inline]
    pub fn locate(&self, q: Vector<D>) -> Option<usize> {
        let x = self.grid_coordinates(q);
        let mut i = 0;
        for k in 0..D {
            let v = x.0[k];
            if !(v >= 0.0 && v < self.size[k] as f64) {
                return None;
            }
            i += (v as usize) * self.stride[k];
        }
        Some(i)
    }

    /// Index step (cells) along `axis`.
    #[inline]
    pub fn stride(&self, axis: usize) -> usize {
        self.stride[axis]
    }

    /// The cell `offset` cells (each −1, 0 or 1) from cell i, None beyond the region.
    #[inline]
    pub fn shifted(&self, i: usize, offset: [i8; D]) -> Option<usize> {
        self.shifted_at(i, self.coords(i), offset)
    }

    /// As [`Grid::shifted`], for cell i at coordinates `c` (its [`Grid::coords`], known to the caller).
    #[inline]
    fn shifted_at(&self, i: usize, c: [usize; D], offset: [i8; D]) -> Option<usize> {
        let mut j = i;
        for k in 0..D {
            match offset[k] {
                -1 if c[k] == 0 => return None,
                1 if c[k] + 1 == self.size[k] => return None,
                -1 => j -= self.stride[k],
                1 => j += self.stride[k],
                _ => {}
            }
        }
        Some(j)
    }

    /// The face neighbour of cell i along `axis` in direction `dir` (−1 or 1), None beyond the region.
    #[inline]
    pub fn face(&self, i: usize, axis: usize, dir: i8) -> Option<usize> {
        let mut offset = [0; D];
        offset[axis] = dir;
        self.shifted(i, offset)
    }

    /// As [`Grid::face`], for cell i at coordinates `c` (its [`Grid::coords`], known to the caller).
    #[inline]
    pub fn face_at(&self, i: usize, c: [usize; D], axis: usize, dir: i8) -> Option<usize> {
        match dir {
            -1 if c[axis] == 0 => None,
            1 if c[axis] + 1 == self.size[axis] => None,
            -1 => Some(i - self.stride[axis]),
            _ => Some(i + self.stride[axis]),
        }
    }

    /// The cells `offsets` (each −1, 0 or 1 per axis) from cell i that lie in the region, in the
    /// order given: [`Grid::shifted`] of each, with i's coordinates found once.
    #[inline]
    pub fn around<'a>(
        &'a self,
        i: usize,
        offsets: &'a [[i8; D]],
    ) -> impl Iterator<Item = usize> + 'a {
        let c = self.coords(i);
        offsets
            .iter()
            .filter_map(move |&o| self.shifted_at(i, c, o))
    }

    /// Classifies every cell from the obstacles where they are, for the required clearance c (m). Each
    /// obstacle is looked at only over the cells its bounds reach (every cell for a plane); rows of
    /// cells are classified in parallel.
    pub fn classify(&mut self, obstacles: &[Obstacle<D>], clearance: f64) {
        let r = self.half_diagonal();
        let free_at = clearance + r;
        // Per obstacle, the index box of cells whose centre may be nearer than free_at.
        let reach: Vec<Option<([usize; D], [usize; D])>> = obstacles
            .iter()
            .map(|o| match o.bounds() {
                None => Some(([0; D], self.size.map(|n| n - 1))),
                Some((lo, hi)) => {
                    let (mut a, mut b) = ([0; D], [0; D]);
                    for k in 0..D {
                        let first = ((lo.0[k] - free_at - self.lo.0[k]) / self.h - 0.5).floor();
                        let last = ((hi.0[k] + free_at - self.lo.0[k]) / self.h - 0.5).ceil();
                        if last < 0.0 || first > (self.size[k] - 1) as f64 {
                            return None;
                        }
                        a[k] = first.max(0.0) as usize;
                        b[k] = (last as usize).min(self.size[k] - 1);
                    }
                    Some((a, b))
                }
            })
            .collect();
        let row = self.size[0];
        let mut all = std::mem::take(&mut self.cells);
        let grid = &*self;
        let mut rows: Vec<&mut [u8]> = all.chunks_mut(row).collect();
        parallel::for_each_mut(&mut rows, 4, |r_index, cells| {
            let base = grid.coords(r_index * row);
            for (o, span) in obstacles.iter().zip(&reach) {
                let Some((a, b)) = span else { continue };
                if (1..D).any(|k| base[k] < a[k] || base[k] > b[k]) {
                    continue;
                }
                let mut c = base;
                for x in a[0]..=b[0] {
                    if cells[x] == BLOCKED {
                        continue;
                    }
                    c[0] = x;
                    let delta = o.clearance(grid.centre_of(c));
                    let class = if delta < r {
                        BLOCKED
                    } else if delta < free_at {
                        MARGIN
                    } else {
                        FREE
                    };
                    cells[x] = cells[x].max(class);
                }
            }
        });
        drop(rows);
        self.cells = all;
    }

    /// Blocks every cell whose centre lies within `radius` (m) of `centre` (m): a passage closed.
    pub fn close(&mut self, centre: Vector<D>, radius: f64) {
        for i in 0..self.len() {
            if (self.centre(i) - centre).norm() <= radius {
                self.cells[i] = BLOCKED;
            }
        }
    }

    /// Makes `cells` (free ones) margin cells, flagged in [`Grid::strained`]: cells the law cannot fly
    /// (see docs/planning.md, "Ways the law can fly").
    pub fn strain(&mut self, cells: &[usize]) {
        if self.strained.is_empty() {
            self.strained = vec![false; self.cells.len()];
        }
        for &i in cells {
            self.cells[i] = MARGIN;
            self.strained[i] = true;
        }
    }

    /// Whether the segment from a to b (m) crosses only cells of class ≤ `worst`, walking every cell
    /// it passes through (Amanatides and Woo); false if it leaves the region.
    pub fn segment_clear(&self, a: Vector<D>, b: Vector<D>, worst: u8) -> bool {
        let (x0, x1) = (self.grid_coordinates(a), self.grid_coordinates(b));
        let (Some(start), Some(end)) = (self.locate(a), self.locate(b)) else {
            return false;
        };
        let mut c = self.coords(start);
        let last = self.coords(end);
        let d = x1 - x0;
        let mut step = [0i8; D];
        let mut t_max = [f64::INFINITY; D];
        let mut t_delta = [f64::INFINITY; D];
        for k in 0..D {
            if d.0[k] > 0.0 {
                step[k] = 1;
                t_max[k] = ((c[k] + 1) as f64 - x0.0[k]) / d.0[k];
                t_delta[k] = 1.0 / d.0[k];
            } else if d.0[k] < 0.0 {
                step[k] = -1;
                t_max[k] = (c[k] as f64 - x0.0[k]) / d.0[k];
                t_delta[k] = -1.0 / d.0[k];
            }
        }
        let mut i = start;
        let budget: usize = (0..D).map(|k| c[k].abs_diff(last[k])).sum::<usize>() + 1;
        for _ in 0..budget {
            if self.cells[i] > worst {
                return false;
            }
            if c == last {
                return true;
            }
            let k = (0..D)
                .min_by(|&p, &q| t_max[p].total_cmp(&t_max[q]))
                .unwrap_or(0);
            match self.face(i, k, step[k]) {
                Some(j) => i = j,
                None => return false,
            }
            c[k] = (c[k] as i64 + step[k] as i64) as usize;
            t_max[k] += t_delta[k];
        }
        self.cells[i] <= worst && c == last
    }
}
