//! A static grid over obstacles, so that each agent visits only the obstacles that can act on it.

use super::obstacle::Obstacle;
use super::shapes::Geometry;
use crate::grid::{cell_of, hash};
use crate::vector::Vector;

/// Below this many obstacles every agent simply considers every obstacle.
pub const INDEX_MIN_OBSTACLES: usize = 32;

/// An obstacle whose reach covers more cells than this is a candidate everywhere.
const MAX_CELLS_PER_OBSTACLE: u64 = 4096;

/// A static grid over obstacles: for a position, the obstacles whose reach may cover it, in increasing
/// index order. An obstacle's region is its bounding box grown by its reach beyond the surface; moving
/// obstacles, unbounded ones (the seabed, the surface) and very large ones are candidates everywhere.
///
/// Terms still test their own cut-offs, so a control computed with the index has the same bits as one
/// that visits every obstacle: the index only skips obstacles that contribute nothing.
#[derive(Clone, Debug, Default)]
pub struct ObstacleIndex {
    /// Every obstacle id, for queries when the index is off.
    all: Vec<u32>,
    /// Cell side (m), 0 when the index is off, and its inverse (1/m).
    cell: f64,
    inv_cell: f64,
    mask: u64,
    starts: Vec<u32>,
    ids: Vec<u32>,
}

impl ObstacleIndex {
    /// Built from the obstacles' poses at the start, `obstacles`. `reach[k]`: how far obstacle k's terms act, as a ρ (m) (for a disc, the distance from its centre);
    /// `None` if unbounded (the index is then off).
    pub fn new<const D: usize>(obstacles: &[Obstacle<D>], reach: &[Option<f64>]) -> Self {
        let all: Vec<u32> = (0..obstacles.len() as u32).collect();
        let bounded: Option<Vec<f64>> = reach.iter().copied().collect();
        let reach = match bounded {
            Some(r) if obstacles.len() >= INDEX_MIN_OBSTACLES => r,
            _ => {
                return ObstacleIndex {
                    all,
                    ..Default::default()
                }
            }
        };
        let cell = reach
            .iter()
            .zip(obstacles)
            .map(|(r, o)| r.max(o.r_ref))
            .fold(0.0, f64::max)
            .max(1e-9);
        let inv = 1.0 / cell;
        // Each obstacle goes into every cell its region touches.
        let mut entries: Vec<(u64, u32)> = Vec::new();
        let mut everywhere: Vec<u32> = Vec::new();
        for (k, (o, r)) in obstacles.iter().zip(&reach).enumerate() {
            let region = match (o.moves(), o.shape.round(), o.bounds()) {
                (true, _, _) | (_, _, None) => None,
                // At least the radius, so every obstacle that contains a point is a candidate there.
                (false, Some((centre, radius)), _) => {
                    let r = r.max(radius);
                    Some((centre - Vector([r; D]), centre + Vector([r; D])))
                }
                (false, None, Some((lo, hi))) => {
                    let grow = Vector([(r - o.r_ref).max(0.0); D]);
                    Some((lo - grow, hi + grow))
                }
            };
            let cells = region.map(|(lo, hi)| (cell_of(lo, inv), cell_of(hi, inv)));
            let count = cells.map_or(u64::MAX, |(lo, hi)| {
                (0..D).fold(1u64, |n, a| {
                    n.saturating_mul(hi[a].saturating_sub(lo[a]).saturating_add(1) as u64)
                })
            });
            match cells {
                Some((lo, hi)) if count <= MAX_CELLS_PER_OBSTACLE => {
                    let mut c = lo;
                    'cells: loop {
                        entries.push((hash(c), k as u32));
                        for a in 0..D {
                            if c[a] < hi[a] {
                                c[a] += 1;
                                continue 'cells;
                            }
                            c[a] = lo[a];
                        }
                        break;
                    }
                }
                _ => everywhere.push(k as u32),
            }
        }
        let buckets = (2 * entries.len()).next_power_of_two().max(1);
        let mask = buckets as u64 - 1;
        let mut lists: Vec<Vec<u32>> = vec![everywhere; buckets];
        for (h, k) in entries {
            lists[(h & mask) as usize].push(k);
        }
        let mut starts = Vec::with_capacity(buckets + 1);
        let mut ids = Vec::new();
        starts.push(0);
        for mut list in lists {
            list.sort_unstable();
            list.dedup();
            ids.extend(list);
            starts.push(ids.len() as u32);
        }
        ObstacleIndex {
            all,
            cell,
            inv_cell: inv,
            mask,
            starts,
            ids,
        }
    }

    /// Obstacles that may act at `q`, in increasing index order.
    /// Whether [`Self::candidates`] is every obstacle wherever it is asked (few obstacles, no index).
    #[inline]
    pub fn is_everywhere(&self) -> bool {
        self.cell == 0.0
    }

    #[inline]
    pub fn candidates<const D: usize>(&self, q: Vector<D>) -> &[u32] {
        if self.cell == 0.0 {
            return &self.all;
        }
        let b = (hash(cell_of(q, self.inv_cell)) & self.mask) as usize;
        &self.ids[self.starts[b] as usize..self.starts[b + 1] as usize]
    }
}
