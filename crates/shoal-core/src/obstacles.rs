//! Obstacle shapes, their motion, and the distance queries the repulsion terms and metrics need.
//!
//! Every shape answers one question, [`Obstacle::closest`]: the signed distance δ from a point to its
//! surface (m, negative inside) and the outward unit normal n̂ there. Each shape also has a reference
//! radius R_ref (m), and the obstacle terms see it as a disc of that radius: they use
//! ρ = max(0, R_ref + δ) in place of the distance from a disc's centre and â = n̂ in place of the
//! direction from it. For a disc (and a pillar's side) this is exactly the centre distance, computed as
//! before, so disc worlds keep their bits.
//!
//! z is up (3-D): the sea surface is the plane z = 0 and a depth of h m is z = −h.

use crate::error::{finite, positive, Error, Result};
use crate::grid::{cell_of, hash};
use crate::vector::Vector;
use serde::{Deserialize, Serialize};

/// R_ref (m) of polygons, walls, the seabed and the surface when `scale` is not given: the paper's
/// obstacle radius, so that a flat face repels over the same distances as the paper's discs.
pub const DEFAULT_SCALE: f64 = 5.0;

fn default_scale() -> f64 {
    DEFAULT_SCALE
}

/// An obstacle as written in a world description (coordinates in m, velocities in m/s, times in s).
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(tag = "type", rename_all = "snake_case")]
pub enum ObstacleSpec {
    /// A disc (2-D) or sphere (3-D).
    Disc(DiscSpec),
    /// A vertical cylinder (3-D).
    Pillar(PillarSpec),
    /// An axis-aligned box (2-D or 3-D).
    #[serde(rename = "box")]
    AxisBox(BoxSpec),
    /// A closed polygon (2-D).
    Polygon(PolygonSpec),
    /// A chain of segments with a thickness (2-D).
    Wall(WallSpec),
    /// The seabed (3-D): water above z = −depth.
    Seabed(SeabedSpec),
    /// The sea surface or a minimum depth (3-D): water below z = −depth.
    Surface(SurfaceSpec),
}

/// Disc or sphere: `radius` R > 0 m around `centre` (its anchor). R_ref = R.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct DiscSpec {
    pub centre: Vec<f64>,
    pub radius: f64,
    #[serde(default)]
    pub velocity: Option<Vec<f64>>,
    #[serde(default)]
    pub waypoints: Option<Vec<Vec<f64>>>,
}

/// Vertical cylinder (3-D): axis at `centre` = [x, y] (m), `radius` R > 0 m, from `z_min` to `z_max`
/// (m; absent: unbounded). R_ref = R. Anchor: (x, y, middle of the z range, or 0 if unbounded).
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct PillarSpec {
    pub centre: Vec<f64>,
    pub radius: f64,
    #[serde(default)]
    pub z_min: Option<f64>,
    #[serde(default)]
    pub z_max: Option<f64>,
    #[serde(default)]
    pub velocity: Option<Vec<f64>>,
    #[serde(default)]
    pub waypoints: Option<Vec<Vec<f64>>>,
}

/// Axis-aligned box from corner `min` to corner `max` (m), min < max in every coordinate.
/// R_ref = half its smallest side. Anchor: its centre.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct BoxSpec {
    pub min: Vec<f64>,
    pub max: Vec<f64>,
    #[serde(default)]
    pub velocity: Option<Vec<f64>>,
    #[serde(default)]
    pub waypoints: Option<Vec<Vec<f64>>>,
}

/// Closed polygon (2-D): ≥ 3 `vertices` (m) in either order, edges not crossing. R_ref = `scale` (m),
/// > 0, default [`DEFAULT_SCALE`]. Anchor: the centre of its bounding box.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct PolygonSpec {
    pub vertices: Vec<Vec<f64>>,
    #[serde(default = "default_scale")]
    pub scale: f64,
    #[serde(default)]
    pub velocity: Option<Vec<f64>>,
    #[serde(default)]
    pub waypoints: Option<Vec<Vec<f64>>>,
}

/// Wall (2-D): the segments joining ≥ 2 `points` (m), `thickness` > 0 m across (round ends).
/// R_ref = `scale` (m), > 0, default [`DEFAULT_SCALE`]. Anchor: the centre of its points' bounding box.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct WallSpec {
    pub points: Vec<Vec<f64>>,
    pub thickness: f64,
    #[serde(default = "default_scale")]
    pub scale: f64,
    #[serde(default)]
    pub velocity: Option<Vec<f64>>,
    #[serde(default)]
    pub waypoints: Option<Vec<Vec<f64>>>,
}

/// Seabed (3-D): the plane z = −`depth` (depth > 0 m), water above. R_ref = `scale` (m), > 0.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SeabedSpec {
    pub depth: f64,
    #[serde(default = "default_scale")]
    pub scale: f64,
}

/// Surface (3-D): the plane z = −`depth` (depth ≥ 0 m, default 0: the sea surface), water below.
/// R_ref = `scale` (m), > 0.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SurfaceSpec {
    #[serde(default)]
    pub depth: f64,
    #[serde(default = "default_scale")]
    pub scale: f64,
}

/// A shape's geometry at one time (m).
#[derive(Clone, Debug, PartialEq)]
pub enum Shape<const D: usize> {
    /// Disc (2-D) or sphere (3-D).
    Disc { centre: Vector<D>, radius: f64 },
    /// Vertical cylinder (3-D) around the vertical line through `centre` (its z is unused).
    Pillar {
        centre: Vector<D>,
        radius: f64,
        z_min: f64,
        z_max: f64,
    },
    /// Axis-aligned box.
    Box { min: Vector<D>, max: Vector<D> },
    /// Closed polygon (2-D); `turn` is +1 for counter-clockwise vertices, −1 for clockwise.
    Polygon { vertices: Vec<Vector<D>>, turn: f64 },
    /// Segment chain (2-D) with half its thickness.
    Wall {
        points: Vec<Vector<D>>,
        half_thickness: f64,
    },
    /// Horizontal plane (3-D) z = `z`; water on the side `up` points to (+1: above, −1: below).
    Plane { z: f64, up: f64 },
}

/// What [`Obstacle::closest`] answers.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Nearest<const D: usize> {
    /// Signed distance to the surface δ (m): negative inside.
    pub delta: f64,
    /// Outward unit normal n̂ at the closest surface point (the closest point is q − δ n̂); zero only at
    /// a disc's or sphere's centre and on a pillar's axis inside it.
    pub normal: Vector<D>,
}

/// Where an obstacle's anchor goes.
#[derive(Clone, Debug, PartialEq)]
enum Motion<const D: usize> {
    Fixed,
    Velocity(Vector<D>),
    /// Times (s, increasing) and anchor positions (m).
    Waypoints(Vec<f64>, Vec<Vector<D>>),
}

/// An obstacle: its shape as written, its motion, and its geometry at the current time.
#[derive(Clone, Debug, PartialEq)]
pub struct Obstacle<const D: usize> {
    /// The geometry at the current time (m).
    pub shape: Shape<D>,
    /// R_ref (m), > 0.
    pub r_ref: f64,
    /// The obstacle's velocity at the current time (m/s): zero for a fixed one.
    pub velocity: Vector<D>,
    /// The anchor point's position at the current time (m) (see each shape's spec).
    pub anchor: Vector<D>,
    written: Shape<D>,
    written_anchor: Vector<D>,
    motion: Motion<D>,
}

impl<const D: usize> Obstacle<D> {
    /// A fixed disc (2-D) or sphere (3-D).
    pub fn disc(centre: Vector<D>, radius: f64) -> Self {
        Self::fixed(Shape::Disc { centre, radius }, radius)
    }

    fn fixed(shape: Shape<D>, r_ref: f64) -> Self {
        let anchor = shape.anchor();
        Obstacle {
            written: shape.clone(),
            shape,
            r_ref,
            velocity: Vector::ZERO,
            anchor,
            written_anchor: anchor,
            motion: Motion::Fixed,
        }
    }

    /// Whether the obstacle moves.
    #[inline]
    pub fn moves(&self) -> bool {
        !matches!(self.motion, Motion::Fixed)
    }

    /// Moves the obstacle to where it is at time t (s): geometry, anchor and velocity.
    pub fn set_time(&mut self, t: f64) {
        let (anchor, velocity) = match &self.motion {
            Motion::Fixed => return,
            Motion::Velocity(v) => (self.written_anchor + *v * t, *v),
            Motion::Waypoints(times, points) => follow(times, points, t),
        };
        self.shape
            .translate_from(&self.written, anchor - self.written_anchor);
        self.anchor = anchor;
        self.velocity = velocity;
    }

    /// `(δ, n̂)` at `q`: the signed distance to the surface (m) and the outward unit normal.
    #[inline]
    pub fn closest(&self, q: Vector<D>) -> Nearest<D> {
        self.shape.closest(q)
    }

    /// Signed distance from `q` to the surface (m): negative inside.
    #[inline]
    pub fn clearance(&self, q: Vector<D>) -> f64 {
        match &self.shape {
            Shape::Disc { centre, radius } => (q - *centre).norm() - radius,
            shape => shape.closest(q).delta,
        }
    }

    /// The offset z the obstacle terms use: ‖z‖ = ρ = max(0, R_ref + δ) along n̂. For a disc, exactly
    /// q − centre; for a pillar's side, exactly the horizontal offset from the axis.
    #[inline]
    pub fn offset_vector(&self, q: Vector<D>) -> Vector<D> {
        match &self.shape {
            Shape::Disc { centre, .. } => q - *centre,
            shape => {
                if let Some(z) = shape.pillar_side_offset(q) {
                    return z;
                }
                let n = shape.closest(q);
                n.normal * (self.r_ref + n.delta).max(0.0)
            }
        }
    }

    /// `(ρ, â)`: ρ = max(0, R_ref + δ) (m) and â = n̂ (for a disc, the distance from the centre and the
    /// unit vector from the centre to `q`, zero at the centre).
    #[inline]
    pub fn offset(&self, q: Vector<D>) -> (f64, Vector<D>) {
        match &self.shape {
            Shape::Disc { centre, .. } => {
                let z = q - *centre;
                let rho = z.norm();
                let a = if rho > 0.0 {
                    z * (1.0 / rho)
                } else {
                    Vector::ZERO
                };
                (rho, a)
            }
            shape => {
                if let Some(z) = shape.pillar_side_offset(q) {
                    let rho = z.norm();
                    let a = if rho > 0.0 {
                        z * (1.0 / rho)
                    } else {
                        Vector::ZERO
                    };
                    return (rho, a);
                }
                let n = shape.closest(q);
                ((self.r_ref + n.delta).max(0.0), n.normal)
            }
        }
    }

    /// What a β-agent needs at `q`: `(ρ, â, q̂, μ)` with q̂ the closest surface point and μ the factor
    /// of the tangential velocity (R_ref/ρ on discs, spheres and a pillar's side, 1 on every other
    /// surface); None where ρ = 0 (a disc's centre), where the β-agent is undefined.
    #[inline]
    pub fn beta_point(&self, q: Vector<D>) -> Option<(f64, Vector<D>, Vector<D>, f64)> {
        let curved = |centre: Vector<D>, radius: f64| {
            let (rho, a) = self.offset(q);
            let mu = radius / rho;
            (rho > 0.0).then(|| (rho, a, q * mu + centre * (1.0 - mu), mu))
        };
        match &self.shape {
            Shape::Disc { centre, radius } => curved(*centre, *radius),
            Shape::Pillar { centre, radius, .. } if self.shape.pillar_side_offset(q).is_some() => {
                // The disc formula in x–y (so a pillar in 3-D gives a disc's bits in 2-D), z kept.
                let mut axis = *centre;
                axis.0[2] = q.0[2];
                curved(axis, *radius).map(|(rho, a, mut q_hat, mu)| {
                    q_hat.0[2] = q.0[2];
                    (rho, a, q_hat, mu)
                })
            }
            shape => {
                let n = shape.closest(q);
                let rho = (self.r_ref + n.delta).max(0.0);
                (rho > 0.0).then(|| (rho, n.normal, q - n.normal * n.delta, 1.0))
            }
        }
    }

    /// The axis-aligned bounding box of the current geometry (m), None if unbounded.
    pub fn bounds(&self) -> Option<(Vector<D>, Vector<D>)> {
        let b = self.shape.bounds()?;
        (b.0.is_finite() && b.1.is_finite()).then_some(b)
    }

    /// A short description for messages.
    pub fn describe(&self) -> String {
        match &self.shape {
            Shape::Disc { centre, radius } => format!("centre {:?}, radius {radius} m", centre.0),
            Shape::Pillar { centre, radius, .. } => format!(
                "pillar at [{}, {}], radius {radius} m",
                centre.0[0], centre.0[1]
            ),
            Shape::Box { min, max } => format!("box from {:?} to {:?}", min.0, max.0),
            Shape::Polygon { vertices, .. } => format!("polygon of {} vertices", vertices.len()),
            Shape::Wall { points, .. } => format!("wall of {} points", points.len()),
            Shape::Plane { z, up } => {
                let what = if *up > 0.0 { "seabed" } else { "surface" };
                format!("{what} at z = {z} m")
            }
        }
    }
}

/// Anchor position and velocity at time t along waypoints: linear between rows, held at the ends.
fn follow<const D: usize>(times: &[f64], points: &[Vector<D>], t: f64) -> (Vector<D>, Vector<D>) {
    let last = times.len() - 1;
    if t <= times[0] {
        return (points[0], Vector::ZERO);
    }
    if t >= times[last] {
        return (points[last], Vector::ZERO);
    }
    // The segment [t_k, t_k+1) holding t.
    let k = times.partition_point(|&tk| tk <= t) - 1;
    let span = times[k + 1] - times[k];
    let velocity = (points[k + 1] - points[k]) * (1.0 / span);
    (points[k] + velocity * (t - times[k]), velocity)
}

/// The point of segment [a, b] closest to q, and its squared distance.
#[inline]
fn on_segment<const D: usize>(q: Vector<D>, a: Vector<D>, b: Vector<D>) -> (Vector<D>, f64) {
    let e = b - a;
    let len2 = e.norm_squared();
    let s = if len2 > 0.0 {
        ((q - a).dot(e) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let c = a + e * s;
    (c, (q - c).norm_squared())
}

/// The closest point on a chain of segments (closed: the last vertex joins the first): (point, squared
/// distance, index of its segment). Ties go to the lowest segment.
fn on_chain<const D: usize>(
    q: Vector<D>,
    v: &[Vector<D>],
    closed: bool,
) -> (Vector<D>, f64, usize) {
    let segments = if closed { v.len() } else { v.len() - 1 };
    let mut best = (v[0], f64::INFINITY, 0);
    for i in 0..segments {
        let (c, d2) = on_segment(q, v[i], v[(i + 1) % v.len()]);
        if d2 < best.1 {
            best = (c, d2, i);
        }
    }
    best
}

/// Twice the signed area of the triangle (a, b, q) in x–y: > 0 when q is left of a → b.
#[inline]
fn left_of<const D: usize>(a: Vector<D>, b: Vector<D>, q: Vector<D>) -> f64 {
    (b.0[0] - a.0[0]) * (q.0[1] - a.0[1]) - (q.0[0] - a.0[0]) * (b.0[1] - a.0[1])
}

/// Winding number of a closed polygon around q (x–y); non-zero inside.
fn winding<const D: usize>(q: Vector<D>, v: &[Vector<D>]) -> i64 {
    let mut wn = 0;
    for i in 0..v.len() {
        let (a, b) = (v[i], v[(i + 1) % v.len()]);
        if a.0[1] <= q.0[1] {
            if b.0[1] > q.0[1] && left_of(a, b, q) > 0.0 {
                wn += 1;
            }
        } else if b.0[1] <= q.0[1] && left_of(a, b, q) < 0.0 {
            wn -= 1;
        }
    }
    wn
}

/// The unit vector of `e` turned a quarter to the right in x–y (outward for a counter-clockwise edge).
fn right_normal<const D: usize>(e: Vector<D>) -> Vector<D> {
    let mut n = Vector::ZERO;
    n.0[0] = e.0[1];
    n.0[1] = -e.0[0];
    n.unit_or_zero()
}

fn unit_axis<const D: usize>(k: usize, sign: f64) -> Vector<D> {
    let mut n = Vector::ZERO;
    n.0[k] = sign;
    n
}

impl<const D: usize> Shape<D> {
    /// `(δ, n̂)` at `q` (see [`Nearest`]).
    pub fn closest(&self, q: Vector<D>) -> Nearest<D> {
        match self {
            Shape::Disc { centre, radius } => {
                let z = q - *centre;
                let d = z.norm();
                Nearest {
                    delta: d - radius,
                    normal: if d > 0.0 { z * (1.0 / d) } else { Vector::ZERO },
                }
            }
            Shape::Pillar {
                centre,
                radius,
                z_min,
                z_max,
            } => {
                let mut radial = q - *centre;
                radial.0[2] = 0.0;
                let r = radial.norm();
                let out = if r > 0.0 {
                    radial * (1.0 / r)
                } else {
                    Vector::ZERO
                };
                let d_r = r - radius;
                // Signed distance to the slab z_min ≤ z ≤ z_max, and the cap it is measured to.
                let (d_z, cap) = if q.0[2] - z_max > z_min - q.0[2] {
                    (q.0[2] - z_max, unit_axis(2, 1.0))
                } else {
                    (z_min - q.0[2], unit_axis(2, -1.0))
                };
                if d_r > 0.0 && d_z > 0.0 {
                    let delta = d_r.hypot(d_z);
                    Nearest {
                        delta,
                        normal: (out * d_r + cap * d_z) * (1.0 / delta),
                    }
                } else if d_r >= d_z {
                    Nearest {
                        delta: d_r,
                        normal: out,
                    }
                } else {
                    Nearest {
                        delta: d_z,
                        normal: cap,
                    }
                }
            }
            Shape::Box { min, max } => {
                let mut excess = Vector::ZERO;
                let mut outside = false;
                for k in 0..D {
                    if q.0[k] < min.0[k] {
                        excess.0[k] = q.0[k] - min.0[k];
                        outside = true;
                    } else if q.0[k] > max.0[k] {
                        excess.0[k] = q.0[k] - max.0[k];
                        outside = true;
                    }
                }
                if outside {
                    let d = excess.norm();
                    return Nearest {
                        delta: d,
                        normal: excess * (1.0 / d),
                    };
                }
                // Inside or on the surface: the nearest face (ties: lowest axis, lower face first).
                let mut best = (f64::INFINITY, Vector::ZERO);
                for k in 0..D {
                    for (gap, sign) in [(q.0[k] - min.0[k], -1.0), (max.0[k] - q.0[k], 1.0)] {
                        if gap < best.0 {
                            best = (gap, unit_axis(k, sign));
                        }
                    }
                }
                Nearest {
                    delta: -best.0,
                    normal: best.1,
                }
            }
            Shape::Polygon { vertices, turn } => {
                let (c, d2, i) = on_chain(q, vertices, true);
                let d = d2.sqrt();
                let inside = winding(q, vertices) != 0;
                if d > 0.0 {
                    let sign = if inside { -1.0 } else { 1.0 };
                    Nearest {
                        delta: sign * d,
                        normal: (q - c) * (sign / d),
                    }
                } else {
                    let e = vertices[(i + 1) % vertices.len()] - vertices[i];
                    Nearest {
                        delta: 0.0,
                        normal: right_normal(e) * *turn,
                    }
                }
            }
            Shape::Wall {
                points,
                half_thickness,
            } => {
                let (c, d2, i) = on_chain(q, points, false);
                let d = d2.sqrt();
                let normal = if d > 0.0 {
                    (q - c) * (1.0 / d)
                } else {
                    // On the centre line: the left of the segment's direction.
                    -right_normal(points[i + 1] - points[i])
                };
                Nearest {
                    delta: d - half_thickness,
                    normal,
                }
            }
            Shape::Plane { z, up } => Nearest {
                delta: up * (q.0[2] - z),
                normal: unit_axis(2, *up),
            },
        }
    }

    /// For a pillar whose closest surface point is on its side (q within its z range, and nearer the
    /// side than a cap), the horizontal offset from its axis; otherwise None.
    #[inline]
    fn pillar_side_offset(&self, q: Vector<D>) -> Option<Vector<D>> {
        let Shape::Pillar {
            centre,
            radius,
            z_min,
            z_max,
        } = self
        else {
            return None;
        };
        let mut radial = q - *centre;
        radial.0[2] = 0.0;
        let d_z = (q.0[2] - z_max).max(z_min - q.0[2]);
        if d_z > 0.0 {
            return None;
        }
        let r = radial.norm();
        (r - radius >= d_z).then_some(radial)
    }

    /// The anchor point (m): centre of a disc, box, or bounding box of vertices; see the specs.
    fn anchor(&self) -> Vector<D> {
        match self {
            Shape::Disc { centre, .. } => *centre,
            Shape::Pillar {
                centre,
                z_min,
                z_max,
                ..
            } => {
                let mut a = *centre;
                let mid = 0.5 * (z_min + z_max);
                a.0[2] = if mid.is_finite() { mid } else { 0.0 };
                a
            }
            Shape::Box { min, max } => (*min + *max) * 0.5,
            Shape::Polygon { vertices: v, .. } | Shape::Wall { points: v, .. } => {
                let (lo, hi) = extremes(v);
                (lo + hi) * 0.5
            }
            Shape::Plane { z, .. } => unit_axis(2, *z),
        }
    }

    /// This shape set to `written` moved by `shift` (m), reusing its storage.
    fn translate_from(&mut self, written: &Shape<D>, shift: Vector<D>) {
        match (self, written) {
            (Shape::Disc { centre, .. }, Shape::Disc { centre: c0, .. }) => *centre = *c0 + shift,
            (
                Shape::Pillar {
                    centre,
                    z_min,
                    z_max,
                    ..
                },
                Shape::Pillar {
                    centre: c0,
                    z_min: lo,
                    z_max: hi,
                    ..
                },
            ) => {
                *centre = *c0 + shift;
                *z_min = lo + shift.0[2];
                *z_max = hi + shift.0[2];
            }
            (Shape::Box { min, max }, Shape::Box { min: a, max: b }) => {
                *min = *a + shift;
                *max = *b + shift;
            }
            (Shape::Polygon { vertices: v, .. }, Shape::Polygon { vertices: w, .. })
            | (Shape::Wall { points: v, .. }, Shape::Wall { points: w, .. }) => {
                for (x, x0) in v.iter_mut().zip(w) {
                    *x = *x0 + shift;
                }
            }
            _ => {}
        }
    }

    /// Axis-aligned bounding box (m); None for a plane. A pillar without a z range is infinite in z.
    fn bounds(&self) -> Option<(Vector<D>, Vector<D>)> {
        Some(match self {
            Shape::Disc { centre, radius } => (
                *centre - Vector([*radius; D]),
                *centre + Vector([*radius; D]),
            ),
            Shape::Pillar {
                centre,
                radius,
                z_min,
                z_max,
            } => {
                let (mut lo, mut hi) = (
                    *centre - Vector([*radius; D]),
                    *centre + Vector([*radius; D]),
                );
                lo.0[2] = *z_min;
                hi.0[2] = *z_max;
                (lo, hi)
            }
            Shape::Box { min, max } => (*min, *max),
            Shape::Polygon { vertices, .. } => extremes(vertices),
            Shape::Wall {
                points,
                half_thickness,
            } => {
                let (lo, hi) = extremes(points);
                let h = Vector([*half_thickness; D]);
                (lo - h, hi + h)
            }
            Shape::Plane { .. } => return None,
        })
    }
}

/// Per-axis minimum and maximum of points.
fn extremes<const D: usize>(v: &[Vector<D>]) -> (Vector<D>, Vector<D>) {
    let mut lo = Vector([f64::INFINITY; D]);
    let mut hi = Vector([f64::NEG_INFINITY; D]);
    for x in v {
        for k in 0..D {
            lo.0[k] = lo.0[k].min(x.0[k]);
            hi.0[k] = hi.0[k].max(x.0[k]);
        }
    }
    (lo, hi)
}

// ---- compiling the written obstacles ---------------------------------------------------------------------

fn points<const D: usize>(rows: &[Vec<f64>], key: &str, at_least: usize) -> Result<Vec<Vector<D>>> {
    if rows.len() < at_least {
        return Err(Error::invalid(
            key,
            format!("{rows:?}"),
            format!("needs at least {at_least} points"),
        ));
    }
    rows.iter()
        .enumerate()
        .map(|(i, row)| crate::spec::point::<D>(row, &format!("{key}[{i}]")))
        .collect()
}

fn only_in(dim: usize, key: &str, name: &str, wanted: usize, hint: &str) -> Result<()> {
    if dim == wanted {
        Ok(())
    } else {
        Err(Error::invalid(
            format!("{key}.type"),
            name,
            format!("is a {wanted}-D obstacle (dim = {dim}){hint}"),
        ))
    }
}

/// Whether segments [a, b] and [c, d] (x–y) share a point.
fn segments_meet<const D: usize>(a: Vector<D>, b: Vector<D>, c: Vector<D>, d: Vector<D>) -> bool {
    let (d1, d2) = (left_of(a, b, c), left_of(a, b, d));
    let (d3, d4) = (left_of(c, d, a), left_of(c, d, b));
    if ((d1 > 0.0 && d2 < 0.0) || (d1 < 0.0 && d2 > 0.0))
        && ((d3 > 0.0 && d4 < 0.0) || (d3 < 0.0 && d4 > 0.0))
    {
        return true;
    }
    let within = |p: Vector<D>, q: Vector<D>, r: Vector<D>| {
        r.0[0] >= p.0[0].min(q.0[0])
            && r.0[0] <= p.0[0].max(q.0[0])
            && r.0[1] >= p.0[1].min(q.0[1])
            && r.0[1] <= p.0[1].max(q.0[1])
    };
    (d1 == 0.0 && within(a, b, c))
        || (d2 == 0.0 && within(a, b, d))
        || (d3 == 0.0 && within(c, d, a))
        || (d4 == 0.0 && within(c, d, b))
}

fn polygon<const D: usize>(spec: &PolygonSpec, key: &str) -> Result<Shape<D>> {
    let key_v = format!("{key}.vertices");
    if spec.vertices.len() < 3 {
        return Err(Error::invalid(
            &key_v,
            format!("{:?}", spec.vertices),
            "needs at least 3 vertices",
        ));
    }
    let v = points::<D>(&spec.vertices, &key_v, 3)?;
    let n = v.len();
    let mut area2 = 0.0;
    for i in 0..n {
        let (a, b) = (v[i], v[(i + 1) % n]);
        area2 += a.0[0] * b.0[1] - b.0[0] * a.0[1];
        if a == b {
            return Err(Error::invalid(
                format!("{key_v}[{}]", (i + 1) % n),
                format!("{:?}", b.0),
                format!("repeats vertex {i}: consecutive vertices must differ"),
            ));
        }
    }
    // Edges that are not neighbours must not meet.
    for i in 0..n {
        for j in i + 2..n {
            if i == 0 && j == n - 1 {
                continue;
            }
            if segments_meet(v[i], v[(i + 1) % n], v[j], v[(j + 1) % n]) {
                return Err(Error::invalid(
                    &key_v,
                    format!("{:?}", spec.vertices),
                    format!("edges {i} and {j} cross: a polygon must not intersect itself"),
                ));
            }
        }
    }
    if area2 == 0.0 {
        return Err(Error::invalid(
            &key_v,
            format!("{:?}", spec.vertices),
            "encloses no area",
        ));
    }
    Ok(Shape::Polygon {
        vertices: v,
        turn: area2.signum(),
    })
}

fn motion<const D: usize>(
    velocity: &Option<Vec<f64>>,
    waypoints: &Option<Vec<Vec<f64>>>,
    key: &str,
) -> Result<Motion<D>> {
    match (velocity, waypoints) {
        (None, None) => Ok(Motion::Fixed),
        (Some(_), Some(_)) => Err(Error::invalid(
            format!("{key}.waypoints"),
            "given with velocity",
            "give velocity or waypoints, not both",
        )),
        (Some(v), None) => Ok(Motion::Velocity(crate::spec::point::<D>(
            v,
            &format!("{key}.velocity"),
        )?)),
        (None, Some(rows)) => {
            let key_w = format!("{key}.waypoints");
            if rows.is_empty() {
                return Err(Error::invalid(&key_w, "[]", "needs at least one waypoint"));
            }
            let mut times = Vec::with_capacity(rows.len());
            let mut at = Vec::with_capacity(rows.len());
            for (i, row) in rows.iter().enumerate() {
                let key_i = format!("{key_w}[{i}]");
                if row.len() != D + 1 || row.iter().any(|x| !x.is_finite()) {
                    return Err(Error::invalid(
                        key_i,
                        format!("{row:?}"),
                        format!("must be {} finite numbers [t (s), position (m)]", D + 1),
                    ));
                }
                if let Some(&before) = times.last() {
                    if row[0] <= before {
                        return Err(Error::invalid(
                            key_i,
                            format!("{row:?}"),
                            format!(
                                "times must increase: t = {} s is not after {before} s",
                                row[0]
                            ),
                        ));
                    }
                }
                times.push(row[0]);
                at.push(Vector::from_slice(&row[1..]));
            }
            Ok(Motion::Waypoints(times, at))
        }
    }
}

fn compile_one<const D: usize>(spec: &ObstacleSpec, key: &str) -> Result<Obstacle<D>> {
    let point =
        |values: &[f64], name: &str| crate::spec::point::<D>(values, &format!("{key}.{name}"));
    let (shape, r_ref, velocity, waypoints) = match spec {
        ObstacleSpec::Disc(s) => {
            let centre = point(&s.centre, "centre")?;
            let radius = positive(&format!("{key}.radius"), s.radius, "m")?;
            (
                Shape::Disc { centre, radius },
                radius,
                &s.velocity,
                &s.waypoints,
            )
        }
        ObstacleSpec::Pillar(s) => {
            only_in(D, key, "pillar", 3, "; in 2-D use a disc")?;
            let xy = crate::spec::point::<2>(&s.centre, &format!("{key}.centre"))?;
            let radius = positive(&format!("{key}.radius"), s.radius, "m")?;
            let z_min = s.z_min.unwrap_or(f64::NEG_INFINITY);
            let z_max = s.z_max.unwrap_or(f64::INFINITY);
            for (name, z) in [("z_min", s.z_min), ("z_max", s.z_max)] {
                if let Some(z) = z {
                    finite(&format!("{key}.{name}"), z, "m")?;
                }
            }
            if z_min >= z_max {
                return Err(Error::invalid(
                    format!("{key}.z_max"),
                    z_max,
                    format!("must be above z_min = {z_min} m"),
                ));
            }
            let mut centre = Vector::ZERO;
            centre.0[0] = xy.0[0];
            centre.0[1] = xy.0[1];
            let shape = Shape::Pillar {
                centre,
                radius,
                z_min,
                z_max,
            };
            (shape, radius, &s.velocity, &s.waypoints)
        }
        ObstacleSpec::AxisBox(s) => {
            let min = point(&s.min, "min")?;
            let max = point(&s.max, "max")?;
            if (0..D).any(|k| min.0[k] >= max.0[k]) {
                return Err(Error::invalid(
                    format!("{key}.max"),
                    format!("{:?}", s.max),
                    format!("must exceed min = {:?} in every coordinate", s.min),
                ));
            }
            let r_ref = (0..D)
                .map(|k| 0.5 * (max.0[k] - min.0[k]))
                .fold(f64::INFINITY, f64::min);
            (Shape::Box { min, max }, r_ref, &s.velocity, &s.waypoints)
        }
        ObstacleSpec::Polygon(s) => {
            only_in(D, key, "polygon", 2, "")?;
            let scale = positive(&format!("{key}.scale"), s.scale, "m")?;
            (polygon::<D>(s, key)?, scale, &s.velocity, &s.waypoints)
        }
        ObstacleSpec::Wall(s) => {
            only_in(D, key, "wall", 2, "")?;
            let scale = positive(&format!("{key}.scale"), s.scale, "m")?;
            let thickness = positive(&format!("{key}.thickness"), s.thickness, "m")?;
            let key_p = format!("{key}.points");
            let p = points::<D>(&s.points, &key_p, 2)?;
            if let Some(i) = (1..p.len()).find(|&i| p[i] == p[i - 1]) {
                return Err(Error::invalid(
                    format!("{key_p}[{i}]"),
                    format!("{:?}", s.points[i]),
                    "repeats the point before it: consecutive points must differ",
                ));
            }
            let shape = Shape::Wall {
                points: p,
                half_thickness: 0.5 * thickness,
            };
            (shape, scale, &s.velocity, &s.waypoints)
        }
        ObstacleSpec::Seabed(s) => {
            only_in(D, key, "seabed", 3, "")?;
            let scale = positive(&format!("{key}.scale"), s.scale, "m")?;
            let depth = positive(&format!("{key}.depth"), s.depth, "m")?;
            return Ok(Obstacle::fixed(Shape::Plane { z: -depth, up: 1.0 }, scale));
        }
        ObstacleSpec::Surface(s) => {
            only_in(D, key, "surface", 3, "")?;
            let scale = positive(&format!("{key}.scale"), s.scale, "m")?;
            if !(s.depth.is_finite() && s.depth >= 0.0) {
                return Err(Error::invalid(
                    format!("{key}.depth"),
                    s.depth,
                    "must be a finite depth ≥ 0 m",
                ));
            }
            return Ok(Obstacle::fixed(
                Shape::Plane {
                    z: -s.depth,
                    up: -1.0,
                },
                scale,
            ));
        }
    };
    let mut obstacle = Obstacle::fixed(shape, r_ref);
    obstacle.motion = motion::<D>(velocity, waypoints, key)?;
    obstacle.set_time(0.0);
    Ok(obstacle)
}

pub(crate) fn compile_obstacles<const D: usize>(
    specs: &[ObstacleSpec],
) -> Result<Vec<Obstacle<D>>> {
    specs
        .iter()
        .enumerate()
        .map(|(k, spec)| compile_one(spec, &format!("obstacles[{k}]")))
        .collect()
}

// ---- the obstacle index -----------------------------------------------------------------------------------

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
    /// `reach[k]`: how far obstacle k's terms act, as a ρ (m) (for a disc, the distance from its centre);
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
            let region = match (o.moves(), &o.shape, o.bounds()) {
                (true, _, _) | (_, _, None) => None,
                // At least the radius, so every obstacle that contains a point is a candidate there.
                (false, Shape::Disc { centre, radius }, _) => {
                    let r = r.max(*radius);
                    Some((*centre - Vector([r; D]), *centre + Vector([r; D])))
                }
                (false, _, Some((lo, hi))) => {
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
    #[inline]
    pub fn candidates<const D: usize>(&self, q: Vector<D>) -> &[u32] {
        if self.cell == 0.0 {
            return &self.all;
        }
        let b = (hash(cell_of(q, self.inv_cell)) & self.mask) as usize;
        &self.ids[self.starts[b] as usize..self.starts[b + 1] as usize]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn compile2(json: &str) -> Obstacle<2> {
        let spec: ObstacleSpec = serde_json::from_str(json).unwrap();
        compile_one::<2>(&spec, "obstacles[0]").unwrap()
    }

    #[test]
    fn a_disc_is_seen_exactly_as_before() {
        let o = Obstacle::disc(Vector([3.0, -1.0]), 2.5);
        let q = Vector([7.123456789, 4.987654321]);
        let z = q - Vector([3.0, -1.0]);
        assert_eq!(o.offset_vector(q), z);
        assert_eq!(o.offset(q).0, z.norm());
        assert_eq!(o.clearance(q), z.norm() - 2.5);
    }

    #[test]
    fn box_polygon_and_wall_agree_where_they_are_the_same_square() {
        let square = compile2(r#"{"type": "box", "min": [0, 0], "max": [4, 4]}"#);
        let polygon = compile2(
            r#"{"type": "polygon", "vertices": [[0, 0], [0, 4], [4, 4], [4, 0]], "scale": 2}"#,
        );
        for q in [[6.0, 1.0], [-1.0, -2.0], [1.0, 1.5], [2.0, 3.9], [5.0, 5.0]] {
            let q = Vector(q);
            let (a, b) = (square.closest(q), polygon.closest(q));
            assert!((a.delta - b.delta).abs() < 1e-12, "{q:?}");
            assert!((a.normal - b.normal).norm() < 1e-12, "{q:?}");
        }
        let wall = compile2(r#"{"type": "wall", "points": [[0, 0], [10, 0]], "thickness": 2}"#);
        let n = wall.closest(Vector([5.0, 3.0]));
        assert_eq!((n.delta, n.normal), (2.0, Vector([0.0, 1.0])));
    }

    #[test]
    fn waypoints_are_followed_and_held() {
        let mut o = compile2(
            r#"{"type": "disc", "centre": [0, 0], "radius": 1, "waypoints": [[10, 0, 0], [20, 10, 0]]}"#,
        );
        o.set_time(0.0);
        assert_eq!((o.anchor, o.velocity), (Vector([0.0, 0.0]), Vector::ZERO));
        o.set_time(15.0);
        assert_eq!(
            (o.anchor, o.velocity),
            (Vector([5.0, 0.0]), Vector([1.0, 0.0]))
        );
        o.set_time(30.0);
        assert_eq!((o.anchor, o.velocity), (Vector([10.0, 0.0]), Vector::ZERO));
        assert_eq!(o.clearance(Vector([10.0, 3.0])), 2.0);
    }
}
