//! The world's obstacles: each as compiled, the index of those that may act where, and their poses at any
//! time.

use super::index::ObstacleIndex;
use super::obstacle::{Obstacle, ObstacleModel};
use crate::vector::Vector;

/// Every obstacle of a world as compiled, with the index of which may act at a point.
#[derive(Clone, Debug)]
pub struct Obstacles<const D: usize> {
    /// The obstacles as compiled, in the order written.
    pub models: Vec<ObstacleModel<D>>,
    index: ObstacleIndex,
    moving: bool,
}

impl<const D: usize> Obstacles<D> {
    /// `models` indexed so that obstacle k is a candidate wherever ρ (its reference radius plus the
    /// distance from its surface, m) is within `reach[k]`; None: everywhere (see [`ObstacleIndex`]).
    pub fn new(models: Vec<ObstacleModel<D>>, reach: &[Option<f64>]) -> Self {
        let start: Vec<Obstacle<D>> = models.iter().map(|o| o.at(0.0)).collect();
        Obstacles {
            index: ObstacleIndex::new(&start, reach),
            moving: models.iter().any(ObstacleModel::moves),
            models,
        }
    }

    pub fn len(&self) -> usize {
        self.models.len()
    }

    pub fn is_empty(&self) -> bool {
        self.models.is_empty()
    }

    /// Whether any obstacle moves.
    pub fn moves(&self) -> bool {
        self.moving
    }

    /// Whether [`Self::near`] is every obstacle wherever it is asked (there are few of them).
    #[inline]
    pub fn near_everywhere(&self) -> bool {
        self.index.is_everywhere()
    }

    /// Indices of the obstacles that may act at `q` (all of them when there are few), increasing.
    #[inline]
    pub fn near(&self, q: Vector<D>) -> &[u32] {
        self.index.candidates(q)
    }

    /// Every obstacle where it is at time t (s).
    pub fn at(&self, t: f64) -> Vec<Obstacle<D>> {
        self.models.iter().map(|o| o.at(t)).collect()
    }

    /// Puts `poses` (one per obstacle) where the obstacles are at time t (s); fixed ones stay.
    pub fn pose(&self, t: f64, poses: &mut [Obstacle<D>]) {
        if self.moving {
            for (model, pose) in self.models.iter().zip(poses) {
                model.pose(t, pose);
            }
        }
    }
}

/// The nearest surface to `q` among `poses`: (its signed distance δ (m), its index), (+∞, None)
/// without obstacles; ties go to the lowest index.
pub fn nearest_surface<const D: usize>(
    poses: &[Obstacle<D>],
    q: Vector<D>,
) -> (f64, Option<usize>) {
    poses
        .iter()
        .enumerate()
        .map(|(k, o)| (o.clearance(q), Some(k)))
        .fold(
            (f64::INFINITY, None),
            |best, c| if c.0 < best.0 { c } else { best },
        )
}
