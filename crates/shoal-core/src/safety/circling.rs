//! The backup of a vehicle that cannot rest (its fins turn it only as it moves, a REMUS 100): braking to
//! a stop is no backup for it, since at rest it has no steerage and drifts where its buoyancy takes it
//! (docs/vehicles.md), and in 3-D it cannot even slow below the speed that holds its depth. What it can
//! always fly is its tightest turn to its right, radius R (its turn rate at speed s is at most s/R: the
//! same circle at every speed), while its speed goes to its steerage way v_L at its braking α.
//!
//! Every vehicle of the fleet has the same backup, so once each flies its circle at v_L all turn at the
//! same rate ω = v_L/R: the offset of vehicle i from its circle's centre c_i rotates by the same angle as
//! j's, and their distance `c_i − c_j + Rot(ωt)(r_i − r_j)` comes no nearer than
//! `|‖c_i − c_j‖ − ‖r_i − r_j‖|`, for ever (a closed form; two vehicles side by side on parallel courses
//! keep their distance, two loiterers on a counter-clockwise ring their chord). Before each is at v_L it
//! runs ahead of (or behind) that steady circling by at most `e = Δ|Δ|/(2α)` along its circle (Δ = s − v_L;
//! the offsets r are taken at the steady phases), and a vehicle lags its command by its actuators' lag
//! (at most `|Δ|·lag` more along the circle, `(s·lag)²/(2R)` off it): the distance is kept short by both.

use crate::vector::Vector;

/// The turning backup of a vehicle that cannot rest.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Circling {
    /// Its tightest turning radius R (m), the speed v_L it circles at (m/s, its steerage way; in 3-D
    /// the speed that holds its depth), its braking α (m/s²), its actuators' lag (s) and, in 3-D, the
    /// vertical acceleration (m/s²) it stops a climb or dive with.
    pub radius: f64,
    pub speed: f64,
    pub braking: f64,
    pub lag: f64,
    pub climb: f64,
}

/// One vehicle's circle: its centre and its steady-phase offset from it (m, horizontal), how far (m) it
/// may be from that steady circling before it gets there, and the depths (m) it may pass through while
/// it stops a climb or dive (3-D).
struct Orbit<const D: usize> {
    centre: Vector<D>,
    offset: Vector<D>,
    deviation: f64,
    depths: (f64, f64),
}

impl Circling {
    /// The circle of a vehicle at `q` (m) with velocity `p` (m/s, over the ground) whose heading is
    /// `heading` (rad) when it is at rest; a neighbour at rest whose heading is unknown (None) is taken
    /// where it is.
    fn orbit<const D: usize>(&self, q: Vector<D>, p: Vector<D>, heading: Option<f64>) -> Orbit<D> {
        let s = p.0[0].hypot(p.0[1]);
        let delta = s - self.speed;
        let ahead = delta * delta.abs() / (2.0 * self.braking);
        let deviation =
            ahead.abs() + delta.abs() * self.lag + (s * self.lag).powi(2) / (2.0 * self.radius);
        let depths = if D == 3 {
            let w = p.0[D - 1];
            let z = q.0[D - 1];
            let reach = w * (self.lag + w.abs() / (2.0 * self.climb));
            (z.min(z + reach), z.max(z + reach))
        } else {
            (0.0, 0.0)
        };
        let (cos, sin) = if s > SLOWEST {
            (p.0[0] / s, p.0[1] / s)
        } else if let Some(psi) = heading {
            (psi.cos(), psi.sin())
        } else {
            let mut centre = q;
            if D == 3 {
                centre.0[D - 1] = 0.0;
            }
            return Orbit {
                centre,
                offset: Vector::ZERO,
                deviation,
                depths,
            };
        };
        // Its left normal times R: the offset from the centre, R to its right; turned clockwise by the
        // angle it runs ahead, e/R, to the steady phase.
        let (sin_e, cos_e) = (-ahead / self.radius).sin_cos();
        let (lx, ly) = (-sin * self.radius, cos * self.radius);
        let mut offset = Vector::ZERO;
        (offset.0[0], offset.0[1]) = (cos_e * lx - sin_e * ly, sin_e * lx + cos_e * ly);
        let mut centre = Vector::ZERO;
        (centre.0[0], centre.0[1]) = (q.0[0] + sin * self.radius, q.0[1] - cos * self.radius);
        Orbit {
            centre,
            offset,
            deviation,
            depths,
        }
    }

    /// A lower bound (m) on how close two vehicles come if both fly this backup from now on: i at `qi`,
    /// `pi` (heading `heading` at rest), j at `qj`, `pj` (m, m/s over the ground). Negative: their
    /// circles may cross by that much.
    pub fn gap<const D: usize>(
        &self,
        qi: Vector<D>,
        pi: Vector<D>,
        heading: Option<f64>,
        qj: Vector<D>,
        pj: Vector<D>,
    ) -> f64 {
        let (a, b) = (self.orbit(qi, pi, heading), self.orbit(qj, pj, None));
        let across = ((a.centre - b.centre).norm() - (a.offset - b.offset).norm()).abs()
            - a.deviation
            - b.deviation;
        if D < 3 {
            return across;
        }
        let vertical = (a.depths.0 - b.depths.1).max(b.depths.0 - a.depths.1);
        if vertical <= 0.0 {
            across
        } else {
            across.max(0.0).hypot(vertical)
        }
    }

    /// The backup's acceleration (m/s²) at velocity `p` (m/s) with heading `heading` (rad, read at
    /// rest) over a step `dt` (s): toward v_L along its course, at most α (and no further than v_L
    /// within the step), and s²/R to its right.
    pub fn acceleration<const D: usize>(&self, p: Vector<D>, heading: f64, dt: f64) -> Vector<D> {
        let s = p.0[0].hypot(p.0[1]);
        let (cos, sin) = if s > SLOWEST {
            (p.0[0] / s, p.0[1] / s)
        } else {
            (heading.cos(), heading.sin())
        };
        let along = (self.speed - s).clamp(-self.braking * dt, self.braking * dt) / dt;
        let right = s * s / self.radius;
        let mut u = Vector::ZERO;
        (u.0[0], u.0[1]) = (along * cos + right * sin, along * sin - right * cos);
        u
    }
}

/// Below this speed (m/s) a vehicle's course is its heading.
const SLOWEST: f64 = 1e-3;

#[cfg(test)]
mod tests {
    use super::*;

    fn remus() -> Circling {
        Circling {
            radius: 5.0,
            speed: 0.5,
            braking: 0.1,
            lag: 0.0,
            climb: 0.1,
        }
    }

    #[test]
    fn side_by_side_on_parallel_courses_they_keep_their_distance() {
        let c = remus();
        let g = c.gap(
            Vector([0.0, 0.0]),
            Vector([0.0, 0.5]),
            None,
            Vector([7.0, 0.0]),
            Vector([0.0, 0.5]),
        );
        assert!((g - 7.0).abs() < 1e-12, "{g}");
    }

    #[test]
    fn head_on_their_right_turns_part_them_only_from_far_enough() {
        // Circles of 5 m to each one's right: centres 2R apart across, offsets 2R apart: the gap is
        // √(L² + 4R²) − 2R.
        let c = remus();
        for l in [4.0, 8.0, 20.0] {
            let g = c.gap(
                Vector([0.0, 0.0]),
                Vector([0.5, 0.0]),
                None,
                Vector([l, 0.0]),
                Vector([-0.5, 0.0]),
            );
            let want = (l * l + 100.0_f64).sqrt() - 10.0;
            assert!((g - want).abs() < 1e-9, "{l}: {g} against {want}");
        }
    }

    #[test]
    fn the_bound_holds_on_simulated_backups() {
        // Both fly the backup (braking toward v_L, turning right at s²/R) in small steps: they never
        // come nearer than the bound said at the start.
        let c = Circling {
            lag: 0.0,
            ..remus()
        };
        let starts = [
            ([0.0, 0.0], [1.2, 0.3], [6.0, 1.0], [-0.8, 0.4]),
            ([0.0, 0.0], [0.2, 0.0], [3.0, -4.0], [0.0, 1.5]),
            ([1.0, 2.0], [-0.9, -0.9], [-5.0, 3.0], [0.7, 0.1]),
        ];
        for (qi, pi, qj, pj) in starts {
            let (mut qi, mut pi, mut qj, mut pj) = (Vector(qi), Vector(pi), Vector(qj), Vector(pj));
            let bound = c.gap(qi, pi, None, qj, pj);
            let dt = 1e-3;
            let mut closest = f64::INFINITY;
            for _ in 0..400_000 {
                let (ui, uj) = (c.acceleration(pi, 0.0, dt), c.acceleration(pj, 0.0, dt));
                qi += pi * dt;
                qj += pj * dt;
                pi += ui * dt;
                pj += uj * dt;
                closest = closest.min((qi - qj).norm());
            }
            assert!(
                closest >= bound - 1e-2,
                "closest {closest} below the bound {bound}"
            );
        }
    }
}
