//! The slots of a shape: offsets (m) in the formation's frame (x forward, y left, z up), and the frame
//! that turns with the direction of travel.

use super::spec::Shape;
use crate::vector::Vector;

/// The `n` slot offsets (m) of `shape` at `spacing` (m), in `layers` stacked `layer_spacing` (m) apart
/// (3-D), or the first `n` of `listed`.
pub fn offsets<const D: usize>(
    shape: Shape,
    spacing: f64,
    n: usize,
    layers: usize,
    layer_spacing: f64,
    listed: Option<&[Vec<f64>]>,
) -> Vec<Vector<D>> {
    if let Some(listed) = listed.filter(|_| shape == Shape::Slots) {
        return listed.iter().map(|o| Vector::from_slice(o)).collect();
    }
    let layers = layers.max(1).min(n.max(1));
    let mut out = Vec::with_capacity(n);
    for layer in 0..layers {
        // The AUVs shared among the layers, the first layers taking one more.
        let count = n / layers + usize::from(layer < n % layers);
        let z = (layer as f64 - (layers - 1) as f64 / 2.0) * layer_spacing;
        for (x, y) in flat(shape, spacing, count) {
            let mut o = Vector::ZERO;
            o.0[0] = x;
            o.0[1] = y;
            if D == 3 {
                o.0[2] = z;
            }
            out.push(o);
        }
    }
    out
}

/// The offsets (forward, left) of `n` slots of a named shape in one layer.
fn flat(shape: Shape, s: f64, n: usize) -> Vec<(f64, f64)> {
    let centre = (n as f64 - 1.0) / 2.0;
    match shape {
        Shape::LineAbreast | Shape::Slots => {
            (0..n).map(|k| (0.0, (centre - k as f64) * s)).collect()
        }
        Shape::Column => (0..n).map(|k| (-(k as f64) * s, 0.0)).collect(),
        Shape::Wedge => (0..n)
            .map(|k| {
                let rank = k.div_ceil(2) as f64;
                let side = if k % 2 == 1 { 1.0 } else { -1.0 };
                // Neighbours along an arm are `s` apart: the arm at 45°.
                let step = s / std::f64::consts::SQRT_2;
                (-rank * step, side * rank * step)
            })
            .collect(),
        Shape::Circle => {
            if n == 1 {
                return vec![(0.0, 0.0)];
            }
            let radius = s / (2.0 * (std::f64::consts::PI / n as f64).sin());
            (0..n)
                .map(|k| {
                    let a = 2.0 * std::f64::consts::PI * k as f64 / n as f64;
                    (radius * a.cos(), radius * a.sin())
                })
                .collect()
        }
        Shape::Grid => {
            let across = (n as f64).sqrt().ceil() as usize;
            let rows = n.div_ceil(across);
            let (cx, cy) = ((rows as f64 - 1.0) / 2.0, (across as f64 - 1.0) / 2.0);
            (0..n)
                .map(|k| {
                    (
                        (cx - (k / across) as f64) * s,
                        (cy - (k % across) as f64) * s,
                    )
                })
                .collect()
        }
    }
}

/// The width (m) across the direction of travel that slots `o` take.
pub fn width<const D: usize>(o: &[Vector<D>]) -> f64 {
    let (lo, hi) = o
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v.0[1]), hi.max(v.0[1]))
        });
    if lo.is_finite() {
        hi - lo
    } else {
        0.0
    }
}

/// The farthest (m) a slot of `o` is from the reference point in the horizontal plane.
pub fn radius<const D: usize>(o: &[Vector<D>]) -> f64 {
    o.iter().map(|v| v.0[0].hypot(v.0[1])).fold(0.0, f64::max)
}

/// Offset `o` (forward, left[, up]) in the world for a frame heading `yaw` (rad, from +x toward +y).
/// The frame turns in the horizontal plane only: in 3-D the third offset is along the world's third
/// axis.
#[inline]
pub fn rotate<const D: usize>(o: Vector<D>, yaw: f64) -> Vector<D> {
    Turn::by(yaw).apply(o)
}

/// A frame's heading with its sine and cosine computed once, for turning many offsets by it.
#[derive(Clone, Copy, Debug)]
pub struct Turn {
    /// sin and cos of the heading.
    pub s: f64,
    pub c: f64,
}

impl Turn {
    #[inline]
    pub fn by(yaw: f64) -> Self {
        let (s, c) = yaw.sin_cos();
        Turn { s, c }
    }

    /// Offset `o` in the world (see [`rotate`]).
    #[inline]
    pub fn apply<const D: usize>(self, o: Vector<D>) -> Vector<D> {
        let mut w = o;
        w.0[0] = self.c * o.0[0] - self.s * o.0[1];
        w.0[1] = self.s * o.0[0] + self.c * o.0[1];
        w
    }

    /// The offset in the frame of `w` in the world: the inverse of [`Turn::apply`].
    #[inline]
    pub fn undo<const D: usize>(self, w: Vector<D>) -> Vector<D> {
        let mut o = w;
        o.0[0] = self.c * w.0[0] + self.s * w.0[1];
        o.0[1] = -self.s * w.0[0] + self.c * w.0[1];
        o
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn min_gap(o: &[Vector<3>]) -> f64 {
        let mut m = f64::INFINITY;
        for i in 0..o.len() {
            for j in i + 1..o.len() {
                m = m.min((o[i] - o[j]).norm());
            }
        }
        m
    }

    /// Every named shape puts its slots at least the spacing apart, for any swarm size, in 2-D and in
    /// stacked layers.
    #[test]
    fn slots_are_a_spacing_apart() {
        for shape in [
            Shape::LineAbreast,
            Shape::Column,
            Shape::Wedge,
            Shape::Circle,
            Shape::Grid,
        ] {
            for n in 1..40 {
                for layers in [1, 2, 3] {
                    let o = offsets::<3>(shape, 8.0, n, layers, 6.0, None);
                    assert_eq!(o.len(), n);
                    if n > 1 {
                        let gap = min_gap(&o);
                        assert!(gap >= 6.0 - 1e-9, "{shape:?} n={n} layers={layers}: {gap}");
                        if layers == 1 {
                            assert!(gap >= 8.0 - 1e-9, "{shape:?} n={n}: {gap}");
                        }
                    }
                }
            }
        }
    }

    /// A line abreast of N is (N − 1)·spacing wide and centred; a column has no width.
    #[test]
    fn widths() {
        let line = offsets::<2>(Shape::LineAbreast, 10.0, 5, 1, 10.0, None);
        assert!((width(&line) - 40.0).abs() < 1e-12);
        assert!(line.iter().map(|o| o.0[1]).sum::<f64>().abs() < 1e-12);
        let column = offsets::<2>(Shape::Column, 10.0, 5, 1, 10.0, None);
        assert_eq!(width(&column), 0.0);
        // Heading north, the line's left end is to the west.
        let left = rotate(line[0], std::f64::consts::FRAC_PI_2);
        assert!((left.0[0] + 20.0).abs() < 1e-12 && left.0[1].abs() < 1e-12);
    }
}
