//! Obstacle shapes and the distance queries the repulsion terms and metrics need.

use crate::error::{Error, Result};
use crate::grid::{around, cell_of, hash};
use crate::vector::Vector;
use serde::{Deserialize, Serialize};

/// An obstacle as written in a world description (coordinates in m).
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum ObstacleSpec {
    /// A disc (2-D) or sphere (3-D) of `radius` > 0 m around `centre`.
    Disc { centre: Vec<f64>, radius: f64 },
}

/// A static disc obstacle in R^D.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Disc<const D: usize> {
    pub centre: Vector<D>,
    /// R_k (m), > 0.
    pub radius: f64,
}

impl<const D: usize> Disc<D> {
    /// `(ρ_k, â_k)`: distance from the centre (m) and the unit vector from the centre to `q`
    /// (zero at the centre, where the direction is undefined).
    #[inline]
    pub fn offset(&self, q: Vector<D>) -> (f64, Vector<D>) {
        let z = q - self.centre;
        let rho = z.norm();
        let a = if rho > 0.0 {
            z * (1.0 / rho)
        } else {
            Vector::ZERO
        };
        (rho, a)
    }

    /// Signed distance from `q` to the surface (m): negative inside.
    #[inline]
    pub fn clearance(&self, q: Vector<D>) -> f64 {
        (q - self.centre).norm() - self.radius
    }
}

pub(crate) fn compile_obstacles<const D: usize>(specs: &[ObstacleSpec]) -> Result<Vec<Disc<D>>> {
    specs
        .iter()
        .enumerate()
        .map(|(k, spec)| match spec {
            ObstacleSpec::Disc { centre, radius } => {
                let key = format!("obstacles[{k}]");
                let centre = crate::spec::point::<D>(centre, &format!("{key}.centre"))?;
                if !(radius.is_finite() && *radius > 0.0) {
                    return Err(Error::invalid(
                        format!("{key}.radius"),
                        radius,
                        "must be a finite radius > 0 m",
                    ));
                }
                Ok(Disc {
                    centre,
                    radius: *radius,
                })
            }
        })
        .collect()
}

/// Below this many obstacles every agent simply considers every obstacle.
pub const INDEX_MIN_OBSTACLES: usize = 32;

/// A static grid over obstacles: for a position, the obstacles whose reach (the distance from the centre
/// beyond which no term feels them) may cover it, in increasing index order.
///
/// Terms still test their own cut-offs, so a control computed with the index has the same bits as one
/// that visits every obstacle: the index only skips obstacles that contribute nothing.
#[derive(Clone, Debug, Default)]
pub struct ObstacleIndex {
    /// Every obstacle id, for queries when the index is off.
    all: Vec<u32>,
    /// Cell side (m), 0 when the index is off.
    cell: f64,
    mask: u64,
    starts: Vec<u32>,
    ids: Vec<u32>,
}

impl ObstacleIndex {
    /// `reach[k]`: obstacle k's reach (m) from its centre, `None` if unbounded (the index is then off).
    pub fn new<const D: usize>(obstacles: &[Disc<D>], reach: &[Option<f64>]) -> Self {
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
            .map(|(r, o)| r.max(o.radius))
            .fold(0.0, f64::max)
            .max(1e-9);
        let inv = 1.0 / cell;
        // Each obstacle goes into every cell its reach's bounding box touches (reach ≤ cell side).
        let mut entries: Vec<(u64, u32)> = Vec::new();
        for (k, (o, r)) in obstacles.iter().zip(&reach).enumerate() {
            // At least the radius, so every obstacle that contains a point is a candidate there.
            let r = &r.max(o.radius);
            let lo = cell_of(o.centre - Vector([*r; D]), inv);
            let hi = cell_of(o.centre + Vector([*r; D]), inv);
            // The box spans at most three cells per axis: lo..=lo+2.
            for c in around(lo.map(|v| v + 1)) {
                if c.iter()
                    .zip(&lo)
                    .zip(&hi)
                    .all(|((ck, l), h)| ck >= l && ck <= h)
                {
                    entries.push((hash(c), k as u32));
                }
            }
        }
        let buckets = (2 * entries.len()).next_power_of_two().max(1);
        let mask = buckets as u64 - 1;
        let mut lists: Vec<Vec<u32>> = vec![Vec::new(); buckets];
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
            mask,
            starts,
            ids,
        }
    }

    /// Obstacles that may act at `q`, in increasing index order.
    #[inline]
    pub fn candidates<const D: usize>(&self, q: Vector<D>) -> &[u32] {
        if self.cell == 0.0 {
            return &self.all;
        }
        let b = (hash(cell_of(q, 1.0 / self.cell)) & self.mask) as usize;
        &self.ids[self.starts[b] as usize..self.starts[b + 1] as usize]
    }
}
