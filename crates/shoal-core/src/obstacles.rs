//! Obstacle shapes and the distance queries the repulsion terms and metrics need.

use crate::error::{Error, Result};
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
