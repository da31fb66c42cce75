//! The obstacle shapes, one file each. Every shape answers the same questions ([`Geometry`]): the signed
//! distance to its surface and the normal there, how the obstacle terms see it (ρ and â, the β-point),
//! the curvature the safety filter needs, where a straight path comes closest to it, its anchor, bounds,
//! outline and description. [`Shape`] is the tagged union of them; adding a shape is one file here, one
//! line in `shapes!` below, and its specification (see `obstacles/spec.rs` and `obstacles/compile.rs`).

mod axis_box;
mod bathymetry;
mod chain;
mod disc;
mod pillar;
mod plane;
mod polygon;
mod wall;

pub use axis_box::AxisBox;
pub use bathymetry::Bathymetry;
pub(super) use chain::left_of;
pub use disc::Disc;
pub use pillar::Pillar;
pub use plane::Plane;
pub use polygon::Polygon;
pub use wall::Wall;

use crate::vector::Vector;
use serde::Serialize;

/// What [`Geometry::closest`] answers.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Nearest<const D: usize> {
    /// Signed distance to the surface δ (m): negative inside.
    pub delta: f64,
    /// Outward unit normal n̂ at the closest surface point (the closest point is q − δ n̂); zero only at
    /// a disc's or sphere's centre and on a pillar's axis inside it.
    pub normal: Vector<D>,
}

/// What the obstacle terms need of a β-agent at a point: `(ρ, â, q̂, μ)` with q̂ the closest surface
/// point and μ the factor of the tangential velocity.
pub type BetaPoint<const D: usize> = (f64, Vector<D>, Vector<D>, f64);

/// Unbounded outlines (a pillar without a z range seen from the side) are drawn out to this coordinate
/// (m).
pub const OUTLINE_FAR: f64 = 1e5;

/// One part of a shape's outline in a view whose horizontal axis is coordinate `a` and vertical axis
/// coordinate `b` of the world (m).
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Outline {
    /// A circle of `radius` (m) around `centre`.
    Circle { centre: [f64; 2], radius: f64 },
    /// A closed polygon through `points`.
    Polygon { points: Vec<[f64; 2]> },
    /// A horizontal plane at height `z` (m) seen from the side, water on the side `up` points to (+1:
    /// above, a seabed; −1: below, the surface).
    Band { z: f64, up: f64 },
}

/// What every shape answers (m, m/s; `q` a point of the world).
pub trait Geometry<const D: usize> {
    /// `(δ, n̂)` at `q` (see [`Nearest`]).
    fn closest(&self, q: Vector<D>) -> Nearest<D>;

    /// The signed distance from `q` to the surface (m): negative inside.
    fn clearance(&self, q: Vector<D>) -> f64 {
        self.closest(q).delta
    }

    /// The offset z the obstacle terms use, for a reference radius `r_ref` (m): ‖z‖ = ρ = max(0, R_ref + δ)
    /// along n̂.
    fn offset_vector(&self, q: Vector<D>, r_ref: f64) -> Vector<D> {
        let n = self.closest(q);
        n.normal * (r_ref + n.delta).max(0.0)
    }

    /// `(ρ, â)`: ρ = max(0, R_ref + δ) (m) and â = n̂.
    fn offset(&self, q: Vector<D>, r_ref: f64) -> (f64, Vector<D>) {
        let n = self.closest(q);
        ((r_ref + n.delta).max(0.0), n.normal)
    }

    /// The β-agent at `q` (see [`BetaPoint`]): on a flat surface μ = 1; None where ρ = 0, where the
    /// β-agent is undefined.
    fn beta_point(&self, q: Vector<D>, r_ref: f64) -> Option<BetaPoint<D>> {
        let n = self.closest(q);
        let rho = (r_ref + n.delta).max(0.0);
        (rho > 0.0).then(|| (rho, n.normal, q - n.normal * n.delta, 1.0))
    }

    /// `vᵀ H v` with H the Hessian of the signed distance at `q` (where it is `delta`, and s = n̂·v): the
    /// curvature a moving obstacle's barrier adds. 0 on flat faces; at a corner (≥ 0) it is left out,
    /// which only makes the barrier stricter.
    fn curvature(&self, _q: Vector<D>, _delta: f64, _v: Vector<D>, _s: f64) -> f64 {
        0.0
    }

    /// Where along the segment from `q` to `q + path` the shape is closest: t* ∈ [0, 1], the fraction of
    /// the path. A bracketed golden-section search (exact for convex shapes).
    fn closest_on_path(&self, q: Vector<D>, path: Vector<D>) -> f64 {
        golden_minimum(|t| self.clearance(q + path * t))
    }

    /// The shape's centre and radius when it is a disc or sphere (its distances then have closed
    /// forms), else None.
    fn round(&self) -> Option<(Vector<D>, f64)> {
        None
    }

    /// The anchor point (m) that the shape's motion moves (see each shape).
    fn anchor(&self) -> Vector<D>;

    /// This shape set to `written` moved by `shift` (m), reusing its storage.
    fn translate_from(&mut self, written: &Self, shift: Vector<D>);

    /// The axis-aligned bounding box (m); None when unbounded.
    fn bounds(&self) -> Option<(Vector<D>, Vector<D>)>;

    /// A short description for messages.
    fn describe(&self) -> String;

    /// The outline in the view of coordinates (a, b) (see [`Outline`]); empty where the view does not see
    /// the shape.
    fn outline(&self, a: usize, b: usize) -> Vec<Outline>;

    /// The surface as triangles, for a shape drawn by its depth contours rather than an outline (a
    /// seabed from bathymetry): the nodes (x, y, z) (m) and three node indices per triangle; else None.
    fn mesh(&self) -> Option<Mesh> {
        None
    }
}

/// A triangulated surface: nodes (x, y, z) (m) and three node indices per triangle.
pub type Mesh = (Vec<[f64; 3]>, Vec<[u32; 3]>);

/// The least of f on [0, 1]: the best of a few samples, refined by golden sections in the bracket around
/// it.
fn golden_minimum(f: impl Fn(f64) -> f64) -> f64 {
    const SAMPLES: usize = 6;
    const SECTIONS: usize = 30;
    let step = 1.0 / SAMPLES as f64;
    let (mut best, mut best_f) = (0.0, f(0.0));
    for k in 1..=SAMPLES {
        let t = k as f64 * step;
        let v = f(t);
        if v < best_f {
            (best, best_f) = (t, v);
        }
    }
    let (mut lo, mut hi) = ((best - step).max(0.0), (best + step).min(1.0));
    let ratio = 0.5 * (5.0_f64.sqrt() - 1.0);
    let (mut x1, mut x2) = (hi - ratio * (hi - lo), lo + ratio * (hi - lo));
    let (mut f1, mut f2) = (f(x1), f(x2));
    for _ in 0..SECTIONS {
        if f1 <= f2 {
            (hi, x2, f2) = (x2, x1, f1);
            x1 = hi - ratio * (hi - lo);
            f1 = f(x1);
        } else {
            (lo, x1, f1) = (x1, x2, f2);
            x2 = lo + ratio * (hi - lo);
            f2 = f(x2);
        }
    }
    let middle = 0.5 * (lo + hi);
    if f(middle) < best_f {
        middle
    } else {
        best
    }
}

/// The unit vector along axis k with `sign`.
fn unit_axis<const D: usize>(k: usize, sign: f64) -> Vector<D> {
    let mut n = Vector::ZERO;
    n.0[k] = sign;
    n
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

/// The view (a, b) of a point, or None when the world has fewer coordinates than the view.
fn view<const D: usize>(q: Vector<D>, a: usize, b: usize) -> Option<[f64; 2]> {
    (a < D && b < D).then(|| [q.0[a], q.0[b]])
}

/// Declares [`Shape`], the tagged union of the shapes, and its [`Geometry`] by dispatch: every method
/// of every variant is listed, so a new variant is handled everywhere or does not compile.
macro_rules! shapes {
    ($($variant:ident($shape:ty),)+) => {
        /// A shape's geometry at one time (m).
        #[derive(Clone, Debug, PartialEq)]
        pub enum Shape<const D: usize> {
            $($variant($shape),)+
        }

        impl<const D: usize> Geometry<D> for Shape<D> {
            fn closest(&self, q: Vector<D>) -> Nearest<D> {
                match self { $(Shape::$variant(s) => <$shape as Geometry<D>>::closest(s, q),)+ }
            }
            fn clearance(&self, q: Vector<D>) -> f64 {
                match self { $(Shape::$variant(s) => <$shape as Geometry<D>>::clearance(s, q),)+ }
            }
            fn offset_vector(&self, q: Vector<D>, r_ref: f64) -> Vector<D> {
                match self { $(Shape::$variant(s) => <$shape as Geometry<D>>::offset_vector(s, q, r_ref),)+ }
            }
            fn offset(&self, q: Vector<D>, r_ref: f64) -> (f64, Vector<D>) {
                match self { $(Shape::$variant(s) => <$shape as Geometry<D>>::offset(s, q, r_ref),)+ }
            }
            fn beta_point(&self, q: Vector<D>, r_ref: f64) -> Option<BetaPoint<D>> {
                match self { $(Shape::$variant(s) => <$shape as Geometry<D>>::beta_point(s, q, r_ref),)+ }
            }
            fn curvature(&self, q: Vector<D>, delta: f64, v: Vector<D>, s: f64) -> f64 {
                match self { $(Shape::$variant(x) => <$shape as Geometry<D>>::curvature(x, q, delta, v, s),)+ }
            }
            fn closest_on_path(&self, q: Vector<D>, path: Vector<D>) -> f64 {
                match self { $(Shape::$variant(s) => <$shape as Geometry<D>>::closest_on_path(s, q, path),)+ }
            }
            fn round(&self) -> Option<(Vector<D>, f64)> {
                match self { $(Shape::$variant(s) => <$shape as Geometry<D>>::round(s),)+ }
            }
            fn anchor(&self) -> Vector<D> {
                match self { $(Shape::$variant(s) => <$shape as Geometry<D>>::anchor(s),)+ }
            }
            fn translate_from(&mut self, written: &Self, shift: Vector<D>) {
                match (self, written) {
                    $((Shape::$variant(s), Shape::$variant(w)) => <$shape as Geometry<D>>::translate_from(s, w, shift),)+
                    (pose, written) => *pose = written.clone(), // a pose is always of its own model's shape
                }
            }
            fn bounds(&self) -> Option<(Vector<D>, Vector<D>)> {
                match self { $(Shape::$variant(s) => <$shape as Geometry<D>>::bounds(s),)+ }
            }
            fn describe(&self) -> String {
                match self { $(Shape::$variant(s) => <$shape as Geometry<D>>::describe(s),)+ }
            }
            fn outline(&self, a: usize, b: usize) -> Vec<Outline> {
                match self { $(Shape::$variant(s) => <$shape as Geometry<D>>::outline(s, a, b),)+ }
            }
            fn mesh(&self) -> Option<Mesh> {
                match self { $(Shape::$variant(s) => <$shape as Geometry<D>>::mesh(s),)+ }
            }
        }
    };
}

shapes! {
    Disc(Disc<D>),
    Pillar(Pillar<D>),
    Box(AxisBox<D>),
    Polygon(Polygon<D>),
    Wall(Wall<D>),
    Plane(Plane),
    Bathymetry(Bathymetry),
}

impl<const D: usize> Shape<D> {
    /// Whether the shape's clearance is a signed distance to its surface, which changes by at most the
    /// distance moved: every shape but a seabed from bathymetry (its clearance is not shown to be one).
    pub fn clearance_is_distance(&self) -> bool {
        !matches!(self, Shape::Bathymetry(_))
    }
}
