//! Where recorded frames go: a simulation hands each one to a sink (in-memory arrays here; the Python
//! layer streams them to Parquet or to a user's callback, chunk by chunk).

use crate::error::{Error, Result};
use crate::obstacles::Obstacle;
use crate::vector::Vector;

/// The most steps one call of a simulation's `advance` may ask for.
pub const MAX_ADVANCE_STEPS: u64 = 100_000_000;
/// The most values the frames of one call may hold in memory (frames × (3·N + moving M) × D): 2^28,
/// 2 GiB of f64. A longer run is advanced in chunks (as the Python driver does) or records less often.
pub const MAX_RECORDED_VALUES: u64 = 1 << 28;

/// Refuses, before anything is allocated, an advance of `steps` steps from step `from` that records
/// every `every`-th (0 counts as 1) of `agents` agents and `moving` obstacle anchors (0 when no
/// obstacle moves) in `dim` dimensions beyond [`MAX_ADVANCE_STEPS`] or [`MAX_RECORDED_VALUES`], or
/// whose step count would overflow.
pub fn check_recording(
    from: u64,
    steps: u64,
    every: u64,
    agents: usize,
    moving: usize,
    dim: usize,
) -> Result<()> {
    if steps > MAX_ADVANCE_STEPS || from.checked_add(steps).is_none() {
        return Err(Error::invalid(
            "steps",
            steps,
            format!("must be at most {MAX_ADVANCE_STEPS} per call (advance a long run in chunks)"),
        ));
    }
    let frames = (steps / every.max(1) + 2) as u128;
    let values = frames * (3 * agents as u128 + moving as u128) * dim as u128;
    if values > MAX_RECORDED_VALUES as u128 {
        return Err(Error::invalid(
            "record_every",
            every,
            format!(
                "{steps} steps recorded every {} would hold {values} values in memory, more than \
                 {MAX_RECORDED_VALUES}: advance fewer steps per call, or record less often",
                every.max(1)
            ),
        ));
    }
    Ok(())
}

/// One recorded frame: the state at a step and the controls evaluated at it (each one per agent).
pub struct Frame<'a, const D: usize> {
    pub step: u64,
    /// Time (s).
    pub t: f64,
    /// Positions (m), velocities through the water (m/s), controls (m/s²).
    pub q: &'a [Vector<D>],
    pub p: &'a [Vector<D>],
    pub u: &'a [Vector<D>],
    /// Every obstacle where it is, when some obstacle moves; None otherwise.
    pub obstacles: Option<&'a [Obstacle<D>]>,
}

/// Receives the frames a simulation records, in step order.
pub trait FrameSink<const D: usize> {
    fn frame(&mut self, frame: &Frame<'_, D>);

    /// About `frames` more frames of `agents` agents will come (to reserve room).
    fn expect(&mut self, _frames: usize, _agents: usize) {}
}

/// Recorded frames in memory, flat and row-major: `q`, `p`, `u` have shape (frames, N, D), `t` and `step`
/// (frames,); `obstacles` (frames, M, D) holds every obstacle's anchor (m) when some obstacle moves, else
/// nothing.
#[derive(Clone, Debug, Default)]
pub struct Frames {
    pub step: Vec<u64>,
    pub t: Vec<f64>,
    pub q: Vec<f64>,
    pub p: Vec<f64>,
    pub u: Vec<f64>,
    pub obstacles: Vec<f64>,
}

impl Frames {
    pub fn len(&self) -> usize {
        self.t.len()
    }

    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }
}

impl<const D: usize> FrameSink<D> for Frames {
    fn frame(&mut self, frame: &Frame<'_, D>) {
        self.step.push(frame.step);
        self.t.push(frame.t);
        for (dst, src) in [
            (&mut self.q, frame.q),
            (&mut self.p, frame.p),
            (&mut self.u, frame.u),
        ] {
            let start = dst.len();
            dst.resize(start + src.len() * D, 0.0);
            for (to, v) in dst[start..].chunks_exact_mut(D).zip(src) {
                to.copy_from_slice(&v.0);
            }
        }
        for o in frame.obstacles.unwrap_or_default() {
            self.obstacles.extend_from_slice(&o.anchor.0);
        }
    }

    fn expect(&mut self, frames: usize, agents: usize) {
        self.step.reserve(frames);
        self.t.reserve(frames);
        for dst in [&mut self.q, &mut self.p, &mut self.u] {
            dst.reserve(frames * agents * D);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn recordings_beyond_the_limits_are_refused_before_they_are_made() {
        assert!(check_recording(0, 12_500, 1, 10, 0, 2).is_ok());
        assert!(check_recording(0, MAX_ADVANCE_STEPS + 1, 1_000_000, 1, 0, 2).is_err());
        assert!(check_recording(u64::MAX - 5, 10, 1, 1, 0, 2).is_err());
        // 10^12 steps of the paper's 10 AUVs would be 6·10^13 values.
        assert!(check_recording(0, 1_000_000, 1, 10_000, 0, 3).is_err());
        assert!(check_recording(0, 1_000_000, 1_000, 10_000, 0, 3).is_ok());
        assert!(check_recording(0, 10, 0, 10, 5, 2).is_ok());
    }
}
