//! What a vehicle can do, as the filter counts on it: how hard it brakes, how fast it goes, how soon
//! it answers, and, for a vehicle that swims along its heading, the accelerations it can have at its
//! present speed. The vehicle models give it (`Vehicle::capability`); the filter reads nothing else of
//! them.

use crate::lp::HalfSpace;
use crate::vector::Vector;

/// A vehicle's capability.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Capability {
    /// The deceleration (m/s²) it can hold along its course down to rest: a point mass's a_max (+∞
    /// without one), a torpedo's surge deceleration.
    pub braking: f64,
    /// Largest acceleration ‖u‖ (m/s²) of a point mass (+∞ if none); a torpedo's are in `heading`.
    pub a_max: f64,
    /// Top speed through the water (m/s), if any.
    pub v_max: Option<f64>,
    /// How long (s), ≥ 0, after a command its braking may begin: the actuators' lag.
    pub lag: f64,
    /// For a vehicle that swims along its heading (it cannot slide or swim backwards): its limits.
    /// None: it accelerates in any direction (a point mass).
    pub heading: Option<Heading>,
}

/// The limits of a vehicle that swims along its heading.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Heading {
    /// Largest change of its surge speed (m/s²), either way.
    pub surge: f64,
    /// Largest turn rate (rad/s).
    pub turn_rate: f64,
    /// Its smallest turning radius (m), > 0 for a vehicle whose fins turn it only as it moves (the
    /// turn rate at speed s is then at most s/radius); 0 for one that turns at any speed, on the spot.
    pub radius: f64,
    /// The speed (m/s) below which its fins cannot steer it (steerage way): it is not asked to turn
    /// slower than that; 0 for one that turns at any speed.
    pub steerage: f64,
    /// The slowest speed (m/s) at which it keeps steerage way (in 3-D, and its depth): one that cannot
    /// rest (its fins turn it only as it moves) loiters at it once arrived; 0 for one that can rest.
    pub loiter: f64,
    /// Largest vertical acceleration (m/s²) and vertical speed (m/s) in 3-D.
    pub climb: f64,
    pub climb_rate: f64,
    /// The largest speed (m/s) it may back at, its propeller reversed (0: it never backs). The filter
    /// lets a vehicle below its steerage way back only where going ahead cannot keep its barriers
    /// ([`Capability::astern`]): at rest its box otherwise holds only "ahead".
    pub astern: f64,
}

impl Heading {
    /// The largest sideways (normal) acceleration (m/s²) at horizontal speed `s` (m/s): s·ψ̇_max, and
    /// at most s²/radius for a vehicle that turns only as it moves; none below steerage way.
    pub fn sideways(&self, s: f64) -> f64 {
        if s < self.steerage {
            return 0.0;
        }
        let rate = if self.radius > 0.0 {
            self.turn_rate.min(s / self.radius)
        } else {
            self.turn_rate
        };
        s * rate
    }
}

/// The accelerations a vehicle can have at one state, as an axis-aligned box in its own frame: along
/// its horizontal course t̂, across it n̂ (horizontal), and, in 3-D, vertical ẑ. A point mass's set is
/// the ball ‖u‖ ≤ a_max instead (`frame` None).
#[derive(Clone, Copy, Debug)]
pub struct Achievable<const D: usize> {
    /// (t̂, n̂) and the bounds [lo, hi] of u's component along t̂, n̂ and ẑ.
    frame: Option<(Vector<D>, Vector<D>)>,
    lo: [f64; 3],
    hi: [f64; 3],
    /// The ball's radius (m/s²), +∞ for the box.
    pub radius: f64,
}

impl Capability {
    /// The accelerations (m/s²) available at velocity `p` through the water (m/s) with heading `psi`
    /// (rad, from +x toward +y; read only at rest, where a torpedo's course is its heading) over one step
    /// `dt` (s): within the surge limits and never backwards along the course, within the turn limit
    /// across it, within the top speed, and in 3-D within the vertical limits.
    pub fn achievable<const D: usize>(&self, p: Vector<D>, psi: f64, dt: f64) -> Achievable<D> {
        let Some(h) = &self.heading else {
            return Achievable {
                frame: None,
                lo: [0.0; 3],
                hi: [0.0; 3],
                radius: self.a_max,
            };
        };
        let s = p.0[0].hypot(p.0[1]);
        let (cos, sin) = if s > 0.0 {
            (p.0[0] / s, p.0[1] / s)
        } else {
            (psi.cos(), psi.sin())
        };
        let mut t = Vector::ZERO;
        let mut n = Vector::ZERO;
        (t.0[0], t.0[1]) = (cos, sin);
        (n.0[0], n.0[1]) = (-sin, cos);
        let top = self.v_max.unwrap_or(f64::INFINITY);
        let faster = h.surge.min(((top - s) / dt).max(0.0));
        let slower = h.surge.min(s / dt);
        // At rest a vehicle that turns on the spot may start any way: it turns first (its model turns
        // toward the command, then speeds up along the new heading).
        let side = if s == 0.0 && h.radius == 0.0 {
            h.surge
        } else {
            h.sideways(s)
        };
        let (mut lo, mut hi) = ([-slower, -side, 0.0], [faster, side, 0.0]);
        if s == 0.0 && h.radius == 0.0 {
            lo[0] = -h.surge;
        }
        if D == 3 {
            let w = p.0[2];
            lo[2] = (-h.climb).max((-h.climb_rate - w) / dt).min(0.0);
            hi[2] = h.climb.min((h.climb_rate - w) / dt).max(0.0);
        }
        Achievable {
            frame: Some((t, n)),
            lo,
            hi,
            radius: f64::INFINITY,
        }
    }
}

impl Capability {
    /// The accelerations (m/s²) of a vehicle that may back (`Heading::astern` > 0) at velocity `p`
    /// (m/s, through the water) with heading `psi` (rad) over one step `dt` (s), below its steerage way
    /// (its speed along its heading short of its loiter speed, or astern): along its heading from
    /// backing at most `astern` to its top speed within its surge limit, and across it only while it
    /// moves ahead (astern its fins do not steer it); in 3-D as [`Self::achievable`]. None for a vehicle
    /// that never backs, or one under way.
    pub fn astern<const D: usize>(&self, p: Vector<D>, psi: f64, dt: f64) -> Option<Achievable<D>> {
        let h = self.heading.as_ref().filter(|h| h.astern > 0.0)?;
        let (cos, sin) = (psi.cos(), psi.sin());
        let ahead = p.0[0] * cos + p.0[1] * sin;
        if ahead >= h.loiter {
            return None;
        }
        let mut set = self.achievable(p, psi, dt);
        let mut t = Vector::ZERO;
        let mut n = Vector::ZERO;
        (t.0[0], t.0[1]) = (cos, sin);
        (n.0[0], n.0[1]) = (-sin, cos);
        set.frame = Some((t, n));
        let top = self.v_max.unwrap_or(f64::INFINITY);
        set.lo[0] = -h.surge.min(((ahead + h.astern) / dt).max(0.0));
        set.hi[0] = h.surge.min(((top - ahead) / dt).max(0.0));
        let side = if ahead > 0.0 { h.sideways(ahead) } else { 0.0 };
        (set.lo[1], set.hi[1]) = (-side, side);
        Some(set)
    }
}

impl<const D: usize> Achievable<D> {
    fn axis(&self, k: usize) -> Vector<D> {
        let (t, n) = self.frame.expect("a box");
        match k {
            0 => t,
            1 => n,
            _ => {
                let mut z = Vector::ZERO;
                z.0[D - 1] = 1.0;
                z
            }
        }
    }

    /// The box's faces as half-spaces (none for a ball: the program's radius holds it).
    pub fn faces(&self, out: &mut Vec<HalfSpace<D>>) {
        if self.frame.is_none() {
            return;
        }
        for k in 0..D.min(3) {
            let axis = self.axis(k);
            out.push(HalfSpace {
                normal: axis,
                offset: self.hi[k],
            });
            out.push(HalfSpace {
                normal: -axis,
                offset: -self.lo[k],
            });
        }
    }

    /// The achievable acceleration nearest `u` (m/s²): u clipped to the box, or shortened to the ball.
    pub fn nearest(&self, u: Vector<D>) -> Vector<D> {
        if self.frame.is_none() {
            if self.radius == f64::INFINITY {
                return u; // no norm exceeds it
            }
            let norm = u.norm();
            return if norm > self.radius {
                u * (self.radius / norm)
            } else {
                u
            };
        }
        let mut out = Vector::ZERO;
        for k in 0..D.min(3) {
            let axis = self.axis(k);
            out += axis * axis.dot(u).clamp(self.lo[k], self.hi[k]);
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn torpedo(radius: f64) -> Capability {
        Capability {
            braking: 0.1,
            a_max: f64::INFINITY,
            v_max: Some(1.5),
            lag: 0.0,
            heading: Some(Heading {
                surge: 0.1,
                turn_rate: 0.3,
                radius,
                steerage: 0.0,
                loiter: 0.0,
                climb: 0.1,
                climb_rate: 0.5,
                astern: 0.3,
            }),
        }
    }

    #[test]
    fn a_torpedo_turns_as_its_speed_allows_and_never_swims_backwards() {
        let set = torpedo(5.0).achievable(Vector([0.0, 1.0]), 0.0, 0.1);
        // Across its course (here −x) at most s²/R = 0.2 m/s²; along it (+y) ±0.1.
        let u = set.nearest(Vector([-3.0, -3.0]));
        assert!((u - Vector([-0.2, -0.1])).norm() < 1e-12, "{u:?}");
        let mut faces = Vec::new();
        set.faces(&mut faces);
        assert_eq!(faces.len(), 4);
        assert!(faces.iter().all(|f| f.normal.dot(u) <= f.offset + 1e-12));
        // At 0.005 m/s it slows by at most what it has left in a step.
        let slow = torpedo(5.0).achievable(Vector([0.005, 0.0]), 0.0, 0.1);
        assert!((slow.nearest(Vector([-1.0, 0.0])).0[0] + 0.05).abs() < 1e-12);
        // One that turns on the spot may start any way from rest.
        let rest = torpedo(0.0).achievable(Vector([0.0, 0.0]), 0.0, 0.1);
        assert!((rest.nearest(Vector([0.0, -1.0])).0[1] + 0.1).abs() < 1e-12);
    }

    #[test]
    fn below_steerage_way_a_torpedo_that_may_back_has_a_box_astern_and_none_under_way() {
        let mut remus = torpedo(5.0);
        if let Some(h) = remus.heading.as_mut() {
            h.loiter = 0.5;
        }
        // At rest, pointed along +x: along its heading from −0.1 (astern) to +0.1, nothing across.
        let rest = remus
            .astern(Vector([0.0, 0.0]), 0.0, 0.1)
            .expect("below steerage way");
        let u = rest.nearest(Vector([-3.0, 2.0]));
        assert!((u - Vector([-0.1, 0.0])).norm() < 1e-12, "{u:?}");
        // Backing at its astern speed already (0.3 m/s along −x): no faster astern, ahead as before.
        let backing = remus
            .astern(Vector([-0.3, 0.0]), 0.0, 0.1)
            .expect("backing");
        assert!(backing.nearest(Vector([-1.0, 0.0])).norm() < 1e-12);
        assert!((backing.nearest(Vector([1.0, 0.0])).0[0] - 0.1).abs() < 1e-12);
        // Under way at steerage way it never backs; nor does a torpedo without a propeller astern.
        assert!(remus.astern(Vector([0.5, 0.0]), 0.0, 0.1).is_none());
        if let Some(h) = remus.heading.as_mut() {
            h.astern = 0.0;
        }
        assert!(remus.astern(Vector([0.0, 0.0]), 0.0, 0.1).is_none());
    }
}
