//! The numeric guard of the step loop: a run stops the moment its state stops being finite, or leaves
//! every physical scale, and says which AUV, at which step, and what is the likely cause.
//!
//! An explicit step under gains too large for its time step grows the state geometrically; by the time
//! it overflows, every measure is meaningless. The guard checks the state each step (O(N), beside the
//! O(N·k) of the law) so a run is never recorded past its last meaningful step.

use crate::neighbors::Crowding;
use crate::vector::Vector;
use serde::Serialize;

/// The largest magnitude (in SI units: m, m/s, m/s²) of any coordinate of a position, velocity or
/// control the guard lets through: a billion kilometres, far beyond any vehicle, and small enough
/// that squared distances keep their precision.
pub const STATE_LIMIT: f64 = 1e12;

/// Why a run stopped: the first AUV (by index, from 0) whose state left the finite range.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Divergence {
    /// The AUV, numbered from 0.
    #[serde(rename = "auv")]
    pub agent: usize,
    /// The step at which it was found (the state after that many steps).
    pub step: u64,
    /// Time (s) of that step.
    pub t: f64,
    /// "position", "velocity" or "control"; "crowding" when the neighbour search stopped it.
    pub quantity: &'static str,
    /// The offending vector, as text.
    pub value: String,
    /// The likely cause, in words.
    pub cause: String,
}

/// The stop of a run at `step` (time `step × dt`) by a crowd its neighbour search would not take.
pub fn crowded(crowd: &Crowding, step: u64, dt: f64) -> Divergence {
    Divergence {
        agent: crowd.agent,
        step,
        t: step as f64 * dt,
        quantity: "crowding",
        value: crowd.value(),
        cause: crowd.cause(),
    }
}

fn bad<const D: usize>(v: &Vector<D>) -> bool {
    v.0.iter().any(|x| !x.is_finite() || x.abs() > STATE_LIMIT)
}

/// The first AUV whose position, velocity or control (checked in this order) is not finite or beyond
/// [`STATE_LIMIT`], as a [`Divergence`] at `step` (time `step × dt`); None if the state is sound.
pub fn check<const D: usize>(
    q: &[Vector<D>],
    p: &[Vector<D>],
    u: &[Vector<D>],
    step: u64,
    dt: f64,
) -> Option<Divergence> {
    // The sound state, checked in one pass without a branch per value, which the compiler vectorises
    // (a NaN fails `<=` too).
    let sound = |v: &[Vector<D>]| {
        v.iter().fold(true, |ok, x| {
            x.0.iter().fold(ok, |ok, c| ok & (c.abs() <= STATE_LIMIT))
        })
    };
    if sound(q) && sound(p) && sound(u) {
        return None;
    }
    let found = [("position", q), ("velocity", p), ("control", u)]
        .into_iter()
        .filter_map(|(quantity, values)| {
            values
                .iter()
                .position(bad)
                .map(|i| (i, quantity, values[i]))
        })
        .min_by_key(|&(i, _, _)| i)?;
    let (agent, quantity, value) = found;
    let cause = if step == 0 {
        "the control law's value at the initial state overflows: a gain or a potential's scale is too \
         large for the distances of the scenario"
            .to_string()
    } else {
        format!(
            "the state grew without bound: the time step dt = {dt} s is too large for the control law's \
             gains (an explicit step is unstable once a gain × dt nears 2), or a gain is too large; \
             try a smaller integrator.dt or smaller gains"
        )
    };
    Some(Divergence {
        agent,
        step,
        t: step as f64 * dt,
        quantity,
        value: format!("{:?}", value.0),
        cause,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_sound_state_passes() {
        let v = [Vector([1.0, -2.0]); 3];
        assert_eq!(check(&v, &v, &v, 7, 0.1), None);
    }

    #[test]
    fn the_first_bad_auv_is_named_whatever_the_quantity() {
        let good = [Vector([0.0, 0.0]); 4];
        let mut p = good;
        p[2] = Vector([f64::NAN, 0.0]);
        let mut u = good;
        u[1] = Vector([0.0, f64::INFINITY]);
        let d = check(&good, &p, &u, 10, 0.5).unwrap();
        assert_eq!((d.agent, d.quantity, d.step), (1, "control", 10));
        assert_eq!(d.t, 5.0);
    }

    #[test]
    fn finite_but_beyond_every_scale_is_caught() {
        let mut q = [Vector([0.0, 0.0]); 2];
        q[1] = Vector([2.4e300, 0.0]);
        let d = check(&q, &q, &q, 3, 0.02).unwrap();
        assert_eq!((d.agent, d.quantity), (1, "position"));
        assert!(d.cause.contains("dt = 0.02"));
    }
}
