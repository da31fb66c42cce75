//! The backup of a vehicle that cannot rest (its fins turn it only as it moves, a REMUS 100): braking to
//! a stop is no backup for it, since at rest it has no steerage and drifts where its buoyancy takes it
//! (docs/vehicles.md). What it can fly for ever is: straight on along its course, changing its speed at
//! its braking α to its steerage way v_L, then its tightest turn to its own starboard, radius R, at v_L.
//! The path is what the backup's own acceleration flies (so that h does not fall along it); the
//! vehicle's lag T, by which it follows the command late, is a margin: `|s − v_L|·T` along its path and
//! `(s·T)²/(2R)` off it, for each of the two. Every vehicle of the fleet
//! turns to its own right, as the rules of the road ask, so that two meeting head-on turn apart.
//!
//! Once both circle at v_L they turn at the same rate ω = v_L/R: the offset of each from its circle's
//! centre c rotates by the same angle, and their distance `c_i − c_j + Rot(−ωt)(r_i − r_j)` comes no
//! nearer than `|‖c_i − c_j‖ − ‖r_i − r_j‖|`, for ever (taken when the later of the two begins to circle).
//! Before that the two paths are sampled every [`SAMPLE`] s (the closest approach between samples is
//! short of the sampled one by at most `v_rel²·SAMPLE²/(8d)`, within the margin).

use crate::vector::Vector;

/// The backup manoeuvre of a vehicle that cannot rest, in the horizontal plane.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Circling {
    /// Its tightest turning radius R (m), the speed v_L it circles at (m/s, its steerage way), its
    /// braking α (m/s²) and its actuators' lag (s).
    pub radius: f64,
    pub speed: f64,
    pub braking: f64,
    pub lag: f64,
}

/// One vehicle's backup path: from `q` along the unit course `d` at speed `s`, its speed changing at
/// `a` (±α) from `lag` s until `change` s, straight at v_L until `turn` s, then on its circle.
struct Path {
    q: Vector<2>,
    d: Vector<2>,
    s: f64,
    a: f64,
    lag: f64,
    change: f64,
    turn: f64,
    v: f64,
    radius: f64,
}

impl Path {
    /// Where it is along the straight part, t ≤ turn.
    fn straight(&self, t: f64) -> Vector<2> {
        let along = if t <= self.lag {
            self.s * t
        } else if t <= self.change {
            let tau = t - self.lag;
            self.s * t + 0.5 * self.a * tau * tau
        } else {
            let tau = self.change - self.lag;
            self.s * self.change + 0.5 * self.a * tau * tau + self.v * (t - self.change)
        };
        self.q + self.d * along
    }

    /// Its circle's centre (R to its right where it begins to turn) and its offset from it at `t` ≥ turn.
    fn circle(&self, t: f64) -> (Vector<2>, Vector<2>) {
        let start = self.straight(self.turn);
        let right = Vector([self.d.0[1], -self.d.0[0]]);
        let centre = start + right * self.radius;
        let r0 = right * -self.radius;
        let (sin, cos) = (-(t - self.turn) * self.v / self.radius).sin_cos();
        let offset = Vector([cos * r0.0[0] - sin * r0.0[1], sin * r0.0[0] + cos * r0.0[1]]);
        (centre, offset)
    }

    fn at(&self, t: f64) -> Vector<2> {
        if t <= self.turn {
            self.straight(t)
        } else {
            let (c, r) = self.circle(t);
            c + r
        }
    }
}

impl Circling {
    fn path(&self, q: Vector<2>, p: Vector<2>, heading: f64) -> Path {
        let s = p.norm();
        let d = if s > SLOWEST {
            p * (1.0 / s)
        } else {
            Vector([heading.cos(), heading.sin()])
        };
        let change = (s - self.speed).abs() / self.braking;
        Path {
            q,
            d,
            s,
            a: if s > self.speed {
                -self.braking
            } else {
                self.braking
            },
            lag: 0.0,
            change,
            turn: change,
            v: self.speed,
            radius: self.radius,
        }
    }

    /// How close two vehicles come (m, a lower bound within the sampling) if both fly this backup from
    /// now on: i at `qi`, `pi` (heading `hi` at rest), j at `qj`, `pj` (heading `hj`).
    pub fn gap(&self, qi: Vector<2>, pi: Vector<2>, hi: f64, qj: Vector<2>, pj: Vector<2>, hj: f64) -> f64 {
        let (a, b) = (self.path(qi, pi, hi), self.path(qj, pj, hj));
        let later = a.turn.max(b.turn);
        let steps = (later / SAMPLE).ceil().max(1.0);
        let mut closest = f64::INFINITY;
        for k in 0..=steps as usize {
            let t = later * k as f64 / steps;
            closest = closest.min((a.at(t) - b.at(t)).norm());
        }
        let ((ca, ra), (cb, rb)) = (a.circle(later), b.circle(later));
        closest.min(((ca - cb).norm() - (ra - rb).norm()).abs()) - self.deviation(a.s) - self.deviation(b.s)
    }

    /// How far (m) a vehicle at speed `s` (m/s) may be from its backup's path for its lag.
    fn deviation(&self, s: f64) -> f64 {
        (s - self.speed).abs() * self.lag + (s * self.lag).powi(2) / (2.0 * self.radius)
    }

    /// The backup's acceleration (m/s²) at velocity `p` (m/s) with heading `heading` (rad, read at
    /// rest) over a step `dt` (s): toward v_L along its course at most α, and, at v_L, s²/R to its right.
    pub fn acceleration(&self, p: Vector<2>, heading: f64, dt: f64) -> Vector<2> {
        let s = p.norm();
        let d = if s > SLOWEST {
            p * (1.0 / s)
        } else {
            Vector([heading.cos(), heading.sin()])
        };
        let along = (self.speed - s).clamp(-self.braking * dt, self.braking * dt) / dt;
        let right = if (s - self.speed).abs() <= self.braking * dt {
            s * s / self.radius
        } else {
            0.0
        };
        d * along + Vector([d.0[1], -d.0[0]]) * right
    }
}

/// Below this speed (m/s) a vehicle's course is its heading.
const SLOWEST: f64 = 1e-3;
/// The sampling interval (s) of the paths before both circle.
const SAMPLE: f64 = 0.2;

#[cfg(test)]
mod tests {
    use super::*;

    fn remus() -> Circling {
        Circling {
            radius: 5.0,
            speed: 0.5,
            braking: 0.1,
            lag: 0.0,
        }
    }

    #[test]
    fn side_by_side_on_parallel_courses_they_keep_their_distance() {
        let c = remus();
        let g = c.gap(Vector([0.0, 0.0]), Vector([0.0, 1.0]), 0.0, Vector([7.0, 0.0]), Vector([0.0, 1.0]), 0.0);
        assert!((g - 7.0).abs() < 1e-9, "{g}");
    }

    #[test]
    fn head_on_they_turn_apart() {
        // Both at v_L, head-on on one line L apart: each circles to its right at once: centres 2R apart
        // across and L along, offsets 2R apart.
        let c = remus();
        for l in [8.0, 12.0, 20.0] {
            let g = c.gap(Vector([0.0, 0.0]), Vector([0.5, 0.0]), 0.0, Vector([l, 0.0]), Vector([-0.5, 0.0]), 0.0);
            let along: f64 = l;
            let want = (along.abs().hypot(10.0) - 10.0).min(along.abs());
            assert!((g - want).abs() < 1e-9, "{l}: {g} against {want}");
        }
    }
}
