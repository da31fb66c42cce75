//! Double integrator `q̇ = p`, `ṗ = u` (paper Eq. 2), integrated by semi-implicit (symplectic) Euler.

use crate::vector::Vector;
use rayon::prelude::*;

/// One step for every agent: `p ← p + dt·u`, then the optional speed cap `‖p‖ ≤ v_max`, then `q ← q + dt·p`.
pub fn integrate<const D: usize>(
    q: &mut [Vector<D>],
    p: &mut [Vector<D>],
    u: &[Vector<D>],
    dt: f64,
    v_max: Option<f64>,
) {
    let one = |((qi, pi), &ui): ((&mut Vector<D>, &mut Vector<D>), &Vector<D>)| {
        *pi += ui * dt;
        if let Some(v) = v_max {
            let speed = pi.norm();
            if speed > v {
                *pi = *pi * (v / speed);
            }
        }
        *qi += *pi * dt;
    };
    if q.len() >= crate::control::PARALLEL_MIN_AGENTS {
        q.par_iter_mut()
            .zip(p.par_iter_mut())
            .zip(u.par_iter())
            .with_min_len(256)
            .for_each(one);
    } else {
        q.iter_mut().zip(p.iter_mut()).zip(u.iter()).for_each(one);
    }
}
