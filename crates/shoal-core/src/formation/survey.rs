//! A survey: a lawnmower pattern over a polygon area, flown line abreast so that the AUVs' swaths lie
//! side by side, and the coverage it achieved.
//!
//! **The pattern.** Lines run at `angle` (default: along the polygon's longest edge), `N·spacing` apart
//! (N the AUVs of a layer at the start, so the swaths of one pass meet those of the next), each across the
//! polygon's whole extent at its offset plus a lead of half a swath at each end; consecutive lines are
//! joined by a half circle of radius N·spacing/2, so the innermost AUV turns on a circle of radius
//! spacing/2 and none turns on the spot; where the vehicle needs a wider turn than that (a torpedo's
//! formation, [`super::FormationLaw::turn_radius`]) by a bulb turn of that radius. The first line is the
//! end of the area nearest where the
//! formation comes from.
//!
//! **Coverage.** The area is cut into square cells of `resolution`; a cell whose centre is inside the
//! polygon is seen when it comes within half a swath of an AUV that keeps a slot (a side-scan's swath
//! is the union of these discs along the track). Reported: the area, the area seen, the area seen by
//! more than one AUV (overlap), and the unseen area as regions of 4-connected cells (gaps).

use crate::error::{Result, Table};
use crate::obstacles::segments_meet;
use crate::vector::Vector;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// `[formation.survey]`.
#[derive(Clone, Debug, Deserialize, JsonSchema, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SurveySpec {
    /// The area's polygon (m): at least 3 vertices [x, y], in order, not crossing itself.
    pub area: Vec<Vec<f64>>,
    /// The width (m), > 0, each AUV's sensor sees across its track; the formation's spacing must not
    /// exceed it.
    pub swath: f64,
    /// The lines' direction (degrees from +x toward +y); absent: along the polygon's longest edge.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub angle: Option<f64>,
    /// In 3-D: the depth coordinate (m, the world's third axis) the lines are flown at; absent: the
    /// swarm's mean at the start.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub depth: Option<f64>,
    /// The coverage cells' side (m), > 0; absent: an eighth of the swath.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub resolution: Option<f64>,
}

/// The most coverage cells an area is measured in.
pub const MAX_CELLS: usize = 20_000_000;
/// The most vertices an area's polygon has (its check for crossings compares every pair of edges).
pub const MAX_VERTICES: usize = 10_000;
/// The most lines a lawnmower pattern has.
pub const MAX_LINES: usize = 10_000;

impl SurveySpec {
    pub fn validate(&self, spacing: f64, dim: usize) -> Result<()> {
        let t = Table("formation.survey");
        t.positive("swath", self.swath)?;
        if spacing > self.swath {
            return Err(Table("formation").invalid(
                "spacing",
                spacing,
                format!(
                    "must not exceed the survey's swath, {} m (formation.survey.swath): the AUVs' swaths \
                     would leave gaps between them",
                    self.swath
                ),
            ));
        }
        if let Some(a) = self.angle {
            t.within("angle", a, -360.0, 360.0)?;
        }
        if let Some(d) = self.depth {
            t.within("depth", d, f64::MIN, f64::MAX)?;
            if dim == 2 {
                return Err(t.invalid(
                    "depth",
                    d,
                    "is the third coordinate the lines are flown at: 3-D only",
                ));
            }
        }
        if let Some(r) = self.resolution {
            t.positive("resolution", r)?;
        }
        if self.area.len() < 3 {
            return Err(t.invalid(
                "area",
                format!("{} vertices", self.area.len()),
                "needs at least 3 vertices [x, y]",
            ));
        }
        if self.area.len() > MAX_VERTICES {
            return Err(t.invalid(
                "area",
                format!("{} vertices", self.area.len()),
                format!("must have at most {MAX_VERTICES} vertices"),
            ));
        }
        for (k, v) in self.area.iter().enumerate() {
            if v.len() != 2 || v.iter().any(|x| !x.is_finite()) {
                return Err(t.invalid(
                    &format!("area[{k}]"),
                    format!("{v:?}"),
                    "must be 2 finite numbers [x, y] (m)",
                ));
            }
        }
        let polygon = self.polygon();
        let n = polygon.len();
        if let Some(k) = (0..n).find(|&k| polygon[k] == polygon[(k + 1) % n]) {
            return Err(t.invalid(
                &format!("area[{}]", (k + 1) % n),
                format!("{:?}", self.area[(k + 1) % n]),
                format!("repeats area[{k}]: give each vertex once"),
            ));
        }
        for i in 0..n {
            for j in i + 1..n {
                let adjacent = j == i + 1 || (i == 0 && j == n - 1);
                if !adjacent
                    && segments_meet(
                        Vector::<2>(polygon[i]),
                        Vector(polygon[(i + 1) % n]),
                        Vector(polygon[j]),
                        Vector(polygon[(j + 1) % n]),
                    )
                {
                    return Err(t.invalid(
                        "area",
                        "…",
                        format!("crosses itself (edges {i} and {j} meet): give its vertices in order round it"),
                    ));
                }
            }
        }
        if signed_area(&polygon).abs() <= 0.0 {
            return Err(t.invalid(
                "area",
                "…",
                "must enclose an area (its vertices lie on one line)",
            ));
        }
        let (lo, hi) = bounds(&polygon);
        let r = self.resolution();
        let cells = ((hi[0] - lo[0]) / r).ceil() * ((hi[1] - lo[1]) / r).ceil();
        if cells > MAX_CELLS as f64 {
            return Err(t.invalid(
                "resolution",
                r,
                format!("cuts the area into {cells:.0} cells, more than {MAX_CELLS}: give a coarser one"),
            ));
        }
        let mut any = false;
        cells_inside(&polygon, lo, r, grid_size(lo, hi, r), |_| {
            any = true;
            false
        });
        if !any {
            return Err(t.invalid(
                "resolution",
                r,
                "leaves no coverage cell inside the area (no cell's centre is in it): the area is too small or \
                 too thin for cells this size; give a finer resolution or a larger area",
            ));
        }
        Ok(())
    }

    pub fn polygon(&self) -> Vec<[f64; 2]> {
        self.area.iter().map(|v| [v[0], v[1]]).collect()
    }

    pub fn resolution(&self) -> f64 {
        self.resolution.unwrap_or(self.swath / 8.0)
    }

    /// The lines' direction (rad).
    fn heading(&self) -> f64 {
        if let Some(a) = self.angle {
            return a.to_radians();
        }
        let p = self.polygon();
        let n = p.len();
        let k = (0..n)
            .max_by(|&a, &b| {
                let l = |k: usize| {
                    let (u, v) = (p[k], p[(k + 1) % n]);
                    (v[0] - u[0]).hypot(v[1] - u[1])
                };
                l(a).partial_cmp(&l(b)).unwrap_or(std::cmp::Ordering::Equal)
            })
            .unwrap_or(0);
        let (u, v) = (p[k], p[(k + 1) % n]);
        (v[1] - u[1]).atan2(v[0] - u[0])
    }

    /// Checks that lines `pass` (m) apart are at most [`MAX_LINES`] (`n_layer` the AUVs of a layer, for
    /// the message).
    pub fn check_pass(&self, pass: f64, n_layer: usize) -> Result<()> {
        let a = self.heading();
        let (s, c) = a.sin_cos();
        let across = self.area.iter().map(|p| -s * p[0] + c * p[1]);
        let (lo, hi) = across.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), y| {
            (lo.min(y), hi.max(y))
        });
        let lines = ((hi - lo) / pass).ceil();
        if lines > MAX_LINES as f64 {
            return Err(Table("formation").invalid(
                "spacing",
                pass / n_layer as f64,
                format!(
                    "makes a lawnmower of {lines:.0} lines over the survey's area, {:.1} m across its lines \
                     (a pass is the {n_layer} AUVs of a layer side by side, {pass:.3} m), more than {MAX_LINES}: \
                     give a wider spacing or a smaller area",
                    hi - lo
                ),
            ));
        }
        Ok(())
    }

    /// The reference point's waypoints (m) over the area for a line abreast `width` (m) from side to
    /// side plus one spacing (the distance between passes), coming from `from` (m).
    pub fn lawnmower<const D: usize>(
        &self,
        pass: f64,
        turn: f64,
        from: Vector<D>,
        depth: f64,
    ) -> Vec<Vector<D>> {
        let a = self.heading();
        let (s, c) = a.sin_cos();
        // Into the lines' frame: x' along the lines, y' across.
        let to = |p: [f64; 2]| [c * p[0] + s * p[1], -s * p[0] + c * p[1]];
        let back = |p: [f64; 2]| [c * p[0] - s * p[1], s * p[0] + c * p[1]];
        let polygon: Vec<[f64; 2]> = self.polygon().into_iter().map(to).collect();
        let (lo, hi) = bounds(&polygon);
        let lead = self.swath / 2.0;
        let mut lines = Vec::new();
        let mut y = lo[1] + pass / 2.0;
        loop {
            // The polygon's extent along the band the pass sees, [y − pass/2, y + pass/2].
            let (band_lo, band_hi) = (y - pass / 2.0, y + pass / 2.0);
            if let Some((x0, x1)) = band_extent(&polygon, band_lo.max(lo[1]), band_hi.min(hi[1])) {
                lines.push((y, x0 - lead, x1 + lead));
            }
            if band_hi >= hi[1] || y + pass <= y || lines.len() > MAX_LINES {
                break;
            }
            y += pass;
        }
        let start = to([from.0[0], from.0[1]]);
        // Start at the end nearest `from`, across and along.
        if (start[1] - hi[1]).abs() < (start[1] - lo[1]).abs() {
            lines.reverse();
        }
        let mut forward = lines.first().map_or(true, |&(_, x0, x1)| {
            (start[0] - x0).abs() <= (start[0] - x1).abs()
        });
        let lines = skipping(lines, pass, turn);
        let mut out: Vec<[f64; 2]> = Vec::new();
        for k in 0..lines.len() {
            let (y, mut x0, mut x1) = lines[k];
            // Both ends of a turn at the farther of the two lines' ends, so the turn is a half circle.
            if k > 0 {
                let (_, p0, p1) = lines[k - 1];
                if forward {
                    x0 = x0.min(p0);
                } else {
                    x1 = x1.max(p1);
                }
            }
            if k + 1 < lines.len() {
                let (_, n0, n1) = lines[k + 1];
                if forward {
                    x1 = x1.max(n1);
                } else {
                    x0 = x0.min(n0);
                }
            }
            let (a0, a1) = if forward { (x0, x1) } else { (x1, x0) };
            if k > 0 {
                let last = *out.last().expect("a line before");
                let side = if forward { -1.0 } else { 1.0 };
                let up = if y > last[1] { 1.0 } else { -1.0 };
                let radius = (y - last[1]).abs() / 2.0;
                if turn > 0.0 && radius > turn {
                    // Lines farther apart than the turn's diameter: a quarter circle of radius `turn`
                    // out of the last line, straight across, and a quarter circle into this one.
                    for (centre, first) in [(last[1] + up * turn, 0.0), (y - up * turn, 0.5)] {
                        for j in 0..=TURN_POINTS / 2 {
                            let phi =
                                std::f64::consts::PI * (first + j as f64 / TURN_POINTS as f64);
                            if (first == 0.0 && j == 0) || (first > 0.0 && j == TURN_POINTS / 2) {
                                continue; // the lines' own ends
                            }
                            out.push([
                                a0 + side * turn * phi.sin(),
                                centre - up * turn * phi.cos(),
                            ]);
                        }
                    }
                } else if radius >= turn {
                    // The half circle from the last line's end to this line's start.
                    let centre = [a0, (last[1] + y) / 2.0];
                    for j in 1..TURN_POINTS {
                        let phi = std::f64::consts::PI * j as f64 / TURN_POINTS as f64;
                        out.push([
                            centre[0] + side * radius * phi.sin(),
                            centre[1] - up * radius * phi.cos(),
                        ]);
                    }
                } else {
                    // In the turn's frame: u out past the lines' ends, w across toward the next line.
                    let at = |u: f64, w: f64| [a0 + side * u, last[1] + up * w];
                    bulb_turn(2.0 * radius, turn, &mut |u, w| out.push(at(u, w)));
                }
            }
            out.push([a0, y]);
            out.push([a1, y]);
            forward = !forward;
        }
        out.into_iter()
            .map(|p| {
                let w = back(p);
                let mut v = Vector::ZERO;
                v.0[0] = w[0];
                v.0[1] = w[1];
                if D == 3 {
                    v.0[2] = depth;
                }
                v
            })
            .collect()
    }
}

/// `lines` (each as (across, start, end), in order across the area) in the order they are flown: one
/// after the other where a pass is at least the turn's diameter 2·`turn` (m); otherwise each time the
/// nearest line not yet flown that is at least that far across (skipping lines, as a vehicle that
/// cannot turn tightly surveys), or the nearest if none is, so that few turns need a bulb.
fn skipping(lines: Vec<(f64, f64, f64)>, pass: f64, turn: f64) -> Vec<(f64, f64, f64)> {
    if pass >= 2.0 * turn || lines.len() < 3 {
        return lines;
    }
    let apart = (2.0 * turn / pass).ceil() as usize;
    let mut left: Vec<usize> = (1..lines.len()).collect();
    let mut order = vec![0];
    while !left.is_empty() {
        let at = *order.last().expect("a line flown");
        let gap = |k: usize| k.abs_diff(at);
        let pick = left
            .iter()
            .enumerate()
            .filter(|&(_, &k)| gap(k) >= apart)
            .min_by_key(|&(_, &k)| (gap(k), k))
            .or_else(|| left.iter().enumerate().min_by_key(|&(_, &k)| (gap(k), k)))
            .map(|(j, _)| j)
            .expect("a line left");
        order.push(left.remove(pick));
    }
    order.into_iter().map(|k| lines[k]).collect()
}

/// The points of a bulb (omega) turn from a line's end at (0, 0), heading +u, to the next line's start
/// at (0, d), heading −u, where a half circle (radius d/2) would be tighter than `turn` (m): three arcs
/// of radius R = `turn`, away from the next line by α, round the middle circle (centred on w = d/2,
/// u_c = √(4R² − (d/2 + R)²) out) by 2π − 2β, and back by α, β = atan2(d/2 + R, u_c), α = π/2 − β
/// (each pair of circles tangent).
fn bulb_turn(d: f64, turn: f64, push: &mut impl FnMut(f64, f64)) {
    use std::f64::consts::{FRAC_PI_2, PI};
    let r = turn;
    let u_c = (4.0 * r * r - (d / 2.0 + r).powi(2)).sqrt();
    let beta = (d / 2.0 + r).atan2(u_c);
    // Each arc as (centre, first angle, signed sweep), sampled at most π/TURN_POINTS apart.
    let arcs = [
        ([0.0, -r], FRAC_PI_2, -(FRAC_PI_2 - beta)),
        ([u_c, d / 2.0], beta - PI, 2.0 * PI - 2.0 * beta),
        ([0.0, d + r], -beta, -(FRAC_PI_2 - beta)),
    ];
    for (k, (c, from, sweep)) in arcs.into_iter().enumerate() {
        let n = ((sweep.abs() / (PI / TURN_POINTS as f64)).ceil() as usize).max(1);
        for j in 1..=n {
            if k == 2 && j == n {
                break; // the next line's start follows
            }
            let phi = from + sweep * j as f64 / n as f64;
            push(c[0] + r * phi.cos(), c[1] + r * phi.sin());
        }
    }
}

/// Waypoints on each half circle between lines.
const TURN_POINTS: usize = 12;

/// The smallest and largest x (m) of `polygon` within the band lo ≤ y ≤ hi, if it reaches it.
fn band_extent(polygon: &[[f64; 2]], lo: f64, hi: f64) -> Option<(f64, f64)> {
    let n = polygon.len();
    let (mut x0, mut x1) = (f64::INFINITY, f64::NEG_INFINITY);
    let mut take = |x: f64| {
        x0 = x0.min(x);
        x1 = x1.max(x);
    };
    for k in 0..n {
        let (a, b) = (polygon[k], polygon[(k + 1) % n]);
        if a[1] >= lo && a[1] <= hi {
            take(a[0]);
        }
        for y in [lo, hi] {
            if (a[1] - y) * (b[1] - y) < 0.0 {
                take(a[0] + (b[0] - a[0]) * (y - a[1]) / (b[1] - a[1]));
            }
        }
    }
    (x0 <= x1).then_some((x0, x1))
}

/// The cells along x and y of a grid of side `r` (m) over the bounds `lo`, `hi` (m).
fn grid_size(lo: [f64; 2], hi: [f64; 2], r: f64) -> [usize; 2] {
    [
        (((hi[0] - lo[0]) / r).ceil() as usize).max(1),
        (((hi[1] - lo[1]) / r).ceil() as usize).max(1),
    ]
}

fn bounds(p: &[[f64; 2]]) -> ([f64; 2], [f64; 2]) {
    p.iter().fold(
        ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]),
        |(lo, hi), v| {
            (
                [lo[0].min(v[0]), lo[1].min(v[1])],
                [hi[0].max(v[0]), hi[1].max(v[1])],
            )
        },
    )
}

fn signed_area(p: &[[f64; 2]]) -> f64 {
    let n = p.len();
    (0..n)
        .map(|k| {
            let (a, b) = (p[k], p[(k + 1) % n]);
            a[0] * b[1] - b[0] * a[1]
        })
        .sum::<f64>()
        / 2.0
}

/// Whether `q` is inside `polygon` (even–odd rule).
#[cfg(test)]
fn inside(polygon: &[[f64; 2]], q: [f64; 2]) -> bool {
    let n = polygon.len();
    let mut inside = false;
    for k in 0..n {
        let (a, b) = (polygon[k], polygon[(k + 1) % n]);
        if (a[1] > q[1]) != (b[1] > q[1])
            && q[0] < a[0] + (b[0] - a[0]) * (q[1] - a[1]) / (b[1] - a[1])
        {
            inside = !inside;
        }
    }
    inside
}

/// Calls `f` with the index (row-major) of every cell of the grid at `lo` (m), `r` (m) a side, `size`
/// cells, whose centre is inside `polygon`, until it returns false. Row by row: a centre is inside where
/// an odd number of the row's crossings with the edges lies beyond it (the even–odd rule of `inside`,
/// its comparisons the same), in O(rows · edges + cells).
fn cells_inside(
    polygon: &[[f64; 2]],
    lo: [f64; 2],
    r: f64,
    size: [usize; 2],
    mut f: impl FnMut(usize) -> bool,
) {
    let mut crossings = Vec::new();
    for j in 0..size[1] {
        let y = lo[1] + (j as f64 + 0.5) * r;
        row_crossings(polygon, y, &mut crossings);
        for i in 0..size[0] {
            let x = lo[0] + (i as f64 + 0.5) * r;
            let beyond = crossings.len() - crossings.partition_point(|&c| c <= x);
            if beyond % 2 == 1 && !f(j * size[0] + i) {
                return;
            }
        }
    }
}

/// The x (m), sorted, where the edges of `polygon` cross the row at `y` (by `inside`'s rule), into `out`.
fn row_crossings(polygon: &[[f64; 2]], y: f64, out: &mut Vec<f64>) {
    out.clear();
    let n = polygon.len();
    for k in 0..n {
        let (a, b) = (polygon[k], polygon[(k + 1) % n]);
        if (a[1] > y) != (b[1] > y) {
            out.push(a[0] + (b[0] - a[0]) * (y - a[1]) / (b[1] - a[1]));
        }
    }
    out.sort_by(f64::total_cmp);
}

/// What a survey saw, cell by cell.
#[derive(Clone, Debug)]
pub struct Coverage {
    origin: [f64; 2],
    resolution: f64,
    size: [usize; 2],
    /// Per cell: −1 outside the area, 0 unseen, else 1 + the first AUV that saw it.
    first: Vec<i32>,
    /// Per cell: whether a second AUV saw it.
    again: Vec<bool>,
    radius: f64,
}

/// The coverage of a survey's area at the end.
#[derive(Clone, Debug, Default, Serialize)]
pub struct CoverageReport {
    /// The area (m²), as its cells count it; seen; seen by more than one AUV.
    pub area: f64,
    pub covered: f64,
    pub overlap: f64,
    /// Regions of unseen cells, and the largest (m²).
    pub gaps: u64,
    pub largest_gap: f64,
    pub resolution: f64,
    /// The cells' grid: the lower corner (m), the cells along x and y, and per cell (row-major, y
    /// rows of x): −1 outside the area, 0 unseen, 1 seen by one AUV, 2 by more.
    pub origin: Vec<f64>,
    pub size: Vec<u64>,
    pub cells: Vec<i8>,
    /// The lawnmower's waypoints (m), (K, D) row-major.
    pub pattern: Vec<f64>,
}

impl Coverage {
    pub fn new(spec: &SurveySpec) -> Self {
        let polygon = spec.polygon();
        let (lo, hi) = bounds(&polygon);
        let r = spec.resolution();
        let size = grid_size(lo, hi, r);
        let mut first = vec![-1; size[0] * size[1]];
        cells_inside(&polygon, lo, r, size, |k| {
            first[k] = 0;
            true
        });
        Coverage {
            origin: lo,
            resolution: r,
            size,
            again: vec![false; first.len()],
            first,
            radius: spec.swath / 2.0,
        }
    }

    /// AUV `auv` at `q` (m) sees the cells within half a swath.
    pub fn see<const D: usize>(&mut self, auv: usize, q: Vector<D>) {
        let (r, h) = (self.resolution, self.radius);
        let (x, y) = (q.0[0], q.0[1]);
        let i0 = (((x - h - self.origin[0]) / r).floor().max(0.0)) as usize;
        let j0 = (((y - h - self.origin[1]) / r).floor().max(0.0)) as usize;
        let i1 = (((x + h - self.origin[0]) / r).ceil().max(0.0) as usize).min(self.size[0]);
        let j1 = (((y + h - self.origin[1]) / r).ceil().max(0.0) as usize).min(self.size[1]);
        let id = auv as i32 + 1;
        for j in j0..j1 {
            let cy = self.origin[1] + (j as f64 + 0.5) * r - y;
            for i in i0..i1 {
                let cx = self.origin[0] + (i as f64 + 0.5) * r - x;
                if cx * cx + cy * cy > h * h {
                    continue;
                }
                let k = j * self.size[0] + i;
                match self.first[k] {
                    -1 => {}
                    0 => self.first[k] = id,
                    f if f != id => self.again[k] = true,
                    _ => {}
                }
            }
        }
    }

    pub fn report(&self, pattern: Vec<f64>) -> CoverageReport {
        let cell = self.resolution * self.resolution;
        let inside = self.first.iter().filter(|&&f| f >= 0).count();
        let seen = self.first.iter().filter(|&&f| f > 0).count();
        let overlap = self.again.iter().filter(|&&a| a).count();
        // Gaps: 4-connected regions of unseen cells.
        let [nx, ny] = self.size;
        let mut label = vec![false; self.first.len()];
        let (mut gaps, mut largest) = (0u64, 0usize);
        let mut stack = Vec::new();
        for start in 0..self.first.len() {
            if self.first[start] != 0 || label[start] {
                continue;
            }
            gaps += 1;
            let mut size = 0;
            label[start] = true;
            stack.push(start);
            while let Some(k) = stack.pop() {
                size += 1;
                let (i, j) = (k % nx, k / nx);
                let mut visit = |m: usize| {
                    if self.first[m] == 0 && !label[m] {
                        label[m] = true;
                        stack.push(m);
                    }
                };
                if i > 0 {
                    visit(k - 1);
                }
                if i + 1 < nx {
                    visit(k + 1);
                }
                if j > 0 {
                    visit(k - nx);
                }
                if j + 1 < ny {
                    visit(k + nx);
                }
            }
            largest = largest.max(size);
        }
        CoverageReport {
            area: inside as f64 * cell,
            covered: seen as f64 * cell,
            overlap: overlap as f64 * cell,
            gaps,
            largest_gap: largest as f64 * cell,
            resolution: self.resolution,
            origin: self.origin.to_vec(),
            size: vec![nx as u64, ny as u64],
            cells: self
                .first
                .iter()
                .zip(&self.again)
                .map(|(&f, &a)| match f {
                    -1 => -1,
                    0 => 0,
                    _ if a => 2,
                    _ => 1,
                })
                .collect(),
            pattern,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square(side: f64) -> SurveySpec {
        SurveySpec {
            area: vec![
                vec![0.0, 0.0],
                vec![side, 0.0],
                vec![side, side],
                vec![0.0, side],
            ],
            swath: 10.0,
            angle: Some(0.0),
            depth: None,
            resolution: Some(1.0),
        }
    }

    /// A turn wider than half the pass is a bulb: its points run from the line's end to the next
    /// line's start, no two more than π/12 of arc apart, every step turning at most π/12 (no corner),
    /// and no three consecutive points on a circle tighter than the turn radius.
    #[test]
    fn a_bulb_turn_is_smooth_and_never_tighter_than_asked() {
        let (d, r) = (20.0, 35.0);
        let mut p = vec![[0.0, 0.0]];
        bulb_turn(d, r, &mut |u, w| p.push([u, w]));
        p.push([0.0, d]);
        let heading = |a: [f64; 2], b: [f64; 2]| (b[1] - a[1]).atan2(b[0] - a[0]);
        let mut turned = 0.0;
        for k in 1..p.len() - 1 {
            let step = (p[k + 1][0] - p[k][0]).hypot(p[k + 1][1] - p[k][1]);
            assert!(
                step <= r * std::f64::consts::PI / 12.0 + 1e-9,
                "{k}: {step}"
            );
            let turn = (heading(p[k], p[k + 1]) - heading(p[k - 1], p[k]) + std::f64::consts::PI)
                .rem_euclid(std::f64::consts::TAU)
                - std::f64::consts::PI;
            assert!(
                turn.abs() <= std::f64::consts::PI / 12.0 + 1e-9,
                "{k}: {turn}"
            );
            turned += turn;
            // The circle through three points: radius = abc / (4 area).
            let (a, b, c) = (p[k - 1], p[k], p[k + 1]);
            let side = |x: [f64; 2], y: [f64; 2]| (x[0] - y[0]).hypot(x[1] - y[1]);
            let area = ((b[0] - a[0]) * (c[1] - a[1]) - (c[0] - a[0]) * (b[1] - a[1])).abs() / 2.0;
            if area > 1e-9 {
                let radius = side(a, b) * side(b, c) * side(a, c) / (4.0 * area);
                assert!(radius >= r - 1e-6, "{k}: {radius}");
            }
        }
        // From heading +u (the line's) round to −u, by half a turn net; the first arc turns away.
        assert!(p[1][1] < 0.0);
        let first = heading(p[0], p[1]);
        let last = heading(p[p.len() - 2], p[p.len() - 1]);
        let end = first + turned;
        assert!((end.cos() - last.cos()).abs() < 1e-9 && (end.sin() - last.sin()).abs() < 1e-9);
        assert!((turned - std::f64::consts::PI).abs() < 0.3, "{turned}");
    }

    /// With a turn radius wider than half the pass the lawnmower's lines still cover the same bands,
    /// joined by bulbs that reach beyond the lines' ends.
    #[test]
    fn a_lawnmower_for_a_wide_turn_keeps_its_lines() {
        let s = square(100.0);
        let tight = s.lawnmower::<2>(40.0, 0.0, Vector([-10.0, -10.0]), 0.0);
        let wide = s.lawnmower::<2>(40.0, 50.0, Vector([-10.0, -10.0]), 0.0);
        let on_lines = |w: &[Vector<2>]| {
            w.iter()
                .filter(|v| (v.0[0] + 5.0).abs() < 1e-9 || (v.0[0] - 105.0).abs() < 1e-9)
                .map(|v| (v.0[0], v.0[1]))
                .collect::<Vec<_>>()
        };
        assert_eq!(on_lines(&tight), on_lines(&wide));
        let reach = wide.iter().map(|v| v.0[0]).fold(0.0, f64::max);
        assert!(reach > 105.0 + 50.0, "{reach}");
    }

    /// With a turn radius wider than half the pass and lines enough, the lines are flown skipping the
    /// ones between, each the next at least the turn's diameter across, joined by turns of the radius
    /// asked (quarter circles and a straight across) that reach no farther than it past the lines' ends:
    /// no bulb. Every line is flown once.
    #[test]
    fn a_lawnmower_for_a_wide_turn_skips_lines() {
        let s = square(400.0);
        let w = s.lawnmower::<2>(40.0, 50.0, Vector([-10.0, -10.0]), 0.0);
        let lines: Vec<f64> = w
            .iter()
            .filter(|v| (v.0[0] + 5.0).abs() < 1e-9)
            .map(|v| v.0[1])
            .collect();
        let mut sorted = lines.clone();
        sorted.sort_by(f64::total_cmp);
        let expected: Vec<f64> = (0..10).map(|k| 20.0 + 40.0 * k as f64).collect();
        assert_eq!(sorted, expected, "{lines:?}");
        for pair in lines.windows(2) {
            assert!((pair[1] - pair[0]).abs() >= 100.0, "{lines:?}");
        }
        let (lo, hi) = w.iter().fold((f64::MAX, f64::MIN), |(a, b), v| {
            (a.min(v.0[0]), b.max(v.0[0]))
        });
        assert!(
            lo >= -5.0 - 50.0 - 1e-9 && hi <= 405.0 + 50.0 + 1e-9,
            "{lo} {hi}"
        );
        // Smooth: no corner sharper than the turn's sampling.
        for k in 1..w.len() - 1 {
            let (a, b) = (w[k] - w[k - 1], w[k + 1] - w[k]);
            let cos = a.dot(b) / (a.norm() * b.norm());
            assert!(
                cos > (std::f64::consts::PI / TURN_POINTS as f64).cos() - 1e-9,
                "at {k}: {cos}"
            );
        }
    }

    /// The lines of a square 100 m across, 40 m apart, cover it with a band of 40 m each: three lines
    /// at y = 20, 60, 100, joined by half circles, each line past the square by half a swath.
    #[test]
    fn lawnmower_over_a_square() {
        let s = square(100.0);
        let w = s.lawnmower::<2>(40.0, 0.0, Vector([-10.0, -10.0]), 0.0);
        let lines: Vec<&Vector<2>> = w
            .iter()
            .filter(|v| (v.0[0] + 5.0).abs() < 1e-9 || (v.0[0] - 105.0).abs() < 1e-9)
            .collect();
        assert_eq!(lines.len(), 6);
        assert!((w[0].0[0] + 5.0).abs() < 1e-9 && (w[0].0[1] - 20.0).abs() < 1e-9);
        assert!((w.last().unwrap().0[1] - 100.0).abs() < 1e-9);
        // Every turn point is on the half circle of radius 20 m.
        for v in &w {
            if v.0[0] > 105.0 + 1e-9 {
                let r = ((v.0[0] - 105.0).powi(2) + (v.0[1] - 40.0).powi(2)).sqrt();
                assert!((r - 20.0).abs() < 1e-9, "{v:?}");
            }
        }
    }

    /// Tracks that sweep the square with their swaths see all of it, once; a gap between two tracks
    /// is one gap of the size left out.
    #[test]
    fn coverage_counts_area_gaps_and_overlap() {
        let s = square(40.0);
        let mut c = Coverage::new(&s);
        for step in 0..=400 {
            let x = step as f64 * 0.1;
            c.see(0, Vector([x, 5.0]));
            c.see(1, Vector([x, 35.0]));
            c.see(2, Vector([x, 13.0]));
        }
        let r = c.report(Vec::new());
        assert!((r.area - 1600.0).abs() < 1e-9);
        // y in [0, 18] and [30, 40] seen; (18, 30) not: one gap of 40 × 12 m (to the cells).
        assert_eq!(r.gaps, 1);
        assert!((r.largest_gap - 480.0).abs() <= 40.0, "{}", r.largest_gap);
        assert!((r.covered + r.largest_gap - 1600.0).abs() < 1e-9);
        // AUVs 0 and 2 share y in [8, 10].
        assert!(r.overlap > 40.0 && r.overlap < 160.0, "{}", r.overlap);
    }

    /// The cells inside by rows' crossings are those whose centres `inside` puts inside.
    #[test]
    fn cells_inside_by_rows_are_the_centres_inside() {
        let mut s = square(10.0);
        s.area = vec![
            vec![0.0, 0.0],
            vec![37.0, 3.0],
            vec![20.0, 11.0],
            vec![41.0, 29.0],
            vec![3.0, 33.0],
            vec![12.0, 14.0],
        ];
        s.resolution = Some(0.7);
        let c = Coverage::new(&s);
        let p = s.polygon();
        let mut inside_count = 0;
        for j in 0..c.size[1] {
            for i in 0..c.size[0] {
                let q = [
                    c.origin[0] + (i as f64 + 0.5) * 0.7,
                    c.origin[1] + (j as f64 + 0.5) * 0.7,
                ];
                assert_eq!(c.first[j * c.size[0] + i] == 0, inside(&p, q), "{q:?}");
                inside_count += usize::from(inside(&p, q));
            }
        }
        assert!(inside_count > 100);
    }

    #[test]
    fn a_crossing_polygon_is_refused() {
        let mut s = square(10.0);
        s.area = vec![
            vec![0.0, 0.0],
            vec![10.0, 10.0],
            vec![10.0, 0.0],
            vec![0.0, 10.0],
        ];
        let e = s.validate(5.0, 2).unwrap_err().to_string();
        assert!(
            e.contains("formation.survey.area") && e.contains("crosses itself"),
            "{e}"
        );
        // Touching itself at a vertex, or along an edge; a vertex given twice in a row.
        for area in [
            vec![
                [0.0, 0.0],
                [10.0, 0.0],
                [5.0, 5.0],
                [10.0, 10.0],
                [0.0, 10.0],
                [5.0, 5.0],
            ],
            vec![[0.0, 0.0], [10.0, 0.0], [10.0, 10.0], [5.0, 0.0]],
        ] {
            s.area = area.iter().map(|v| v.to_vec()).collect();
            let e = s.validate(5.0, 2).unwrap_err().to_string();
            assert!(e.contains("crosses itself"), "{e}");
        }
        s.area = vec![
            vec![0.0, 0.0],
            vec![0.0, 0.0],
            vec![10.0, 0.0],
            vec![10.0, 10.0],
        ];
        let e = s.validate(5.0, 2).unwrap_err().to_string();
        assert!(
            e.contains("formation.survey.area[1]") && e.contains("repeats area[0]"),
            "{e}"
        );
        let e = square(10.0).validate(12.0, 2).unwrap_err().to_string();
        assert!(
            e.contains("formation.spacing") && e.contains("swath"),
            "{e}"
        );
    }
}
