//! The measures against a search over every recorded state: the smallest clearances, however the
//! engine avoids searching (obstacles known far from an AUV are not searched again until it has moved).

use shoal_core::{Frames, Simulation, World, WorldSpec};

const DISCS: [([f64; 2], f64); 4] = [
    ([40.0, 42.0], 5.0),
    ([70.0, 66.0], 3.0),
    ([95.0, 100.0], 6.0),
    ([30.0, 90.0], 4.0),
];

/// Each AUV's clearance at a flat state `q` (m): its least `‖q − c‖ − R` over the discs.
fn clearances(q: &[f64]) -> Vec<f64> {
    q.chunks(2)
        .map(|a| {
            DISCS
                .iter()
                .map(|(c, r)| (((a[0] - c[0]).powi(2) + (a[1] - c[1]).powi(2)).sqrt()) - r)
                .fold(f64::INFINITY, f64::min)
        })
        .collect()
}

#[test]
fn smallest_clearances_are_those_of_every_state() {
    let obstacles: Vec<String> = DISCS
        .iter()
        .map(|(c, r)| {
            format!(
                r#"{{"type": "disc", "centre": [{}, {}], "radius": {r}}}"#,
                c[0], c[1]
            )
        })
        .collect();
    let spec = format!(
        r#"{{"dim": 2, "dt": 0.05, "vehicle": {{"type": "double_integrator"}},
            "target": {{"position": [120.0, 120.0], "safe_radius": 5.0}},
            "obstacles": [{}],
            "terms": [{{"type": "exponential_repulsion", "lambda": 50, "alpha_o": 1, "gamma": 2, "n": 2}},
                      {{"type": "exponential_attraction", "lambda": 50, "alpha_g": 5, "beta": 0.5, "m": 2,
                        "l_g": 150, "conic": true}},
                      {{"type": "damping", "c2_gamma": 0.3}}],
            "safety": {{"separation": 1.6, "clearance": 0.8}}}}"#,
        obstacles.join(", ")
    );
    let spec = WorldSpec::from_json(&spec).unwrap();
    let q0 = [
        0.0, 0.0, 10.0, 2.0, 3.0, 30.0, 60.0, 10.0, 20.0, 60.0, 80.0, 40.0,
    ];
    let p0 = [0.0; 12];
    let steps = 3000;
    for every in [1, 7] {
        let mut sim = Simulation::new(World::<2>::new(&spec).unwrap(), &q0, &p0).unwrap();
        let mut frames = Frames::default();
        sim.advance(steps, every, &mut frames);
        let mut all = Frames::default();
        let mut each = Simulation::new(World::<2>::new(&spec).unwrap(), &q0, &p0).unwrap();
        each.advance(steps, 1, &mut all);
        let m = sim.metrics();
        // Each frame's smallest clearance, of the states recorded.
        for (k, q) in frames.q.chunks(12).enumerate() {
            let least = clearances(q).into_iter().fold(f64::INFINITY, f64::min);
            assert_eq!(
                m.series.min_clearance[k].to_bits(),
                least.to_bits(),
                "frame {k}"
            );
        }
        // Each AUV's smallest clearance over every state, and when it was.
        for (i, record) in m.agents.iter().enumerate() {
            let (mut best, mut when) = (f64::INFINITY, f64::NAN);
            for (q, &t) in all.q.chunks(12).zip(&all.t) {
                let c = clearances(q)[i];
                if c < best {
                    (best, when) = (c, t);
                }
            }
            assert_eq!(record.min_clearance.to_bits(), best.to_bits(), "AUV {i}");
            assert_eq!(record.min_clearance_time, when, "AUV {i}");
        }
        let least: Vec<f64> = m.agents.iter().map(|a| a.min_clearance).collect();
        assert!(
            least.iter().any(|&c| c < 6.0),
            "some AUV passes within 6 m: {least:?}"
        );
    }
}

/// AUVs gliding at a constant 1.4 m/s past a wall, a polygon and a box, at distances on either side of
/// the required clearance (0.8 m), in steps of 0.7 m: the steps whose sweep the measures skip (a
/// clearance that is a distance changes by at most the way moved) miss no contact. Each AUV's count of
/// obstacle contacts is the one a dense search along its straight path finds.
#[test]
fn contacts_with_walls_polygons_and_boxes_are_those_of_the_straight_paths() {
    // A wall along y = 0 (x from 20 to 40, 1 m thick), a square polygon and a box further on.
    let wall = |q: [f64; 2]| {
        let x = q[0].clamp(20.0, 40.0);
        ((q[0] - x).powi(2) + q[1].powi(2)).sqrt() - 0.5
    };
    let square = |q: [f64; 2]| {
        let d = [(q[0] - 65.0).abs() - 5.0, q[1].abs() - 5.0];
        let outside = (d[0].max(0.0).powi(2) + d[1].max(0.0).powi(2)).sqrt();
        outside + d[0].max(d[1]).min(0.0)
    };
    let clearance = |q: [f64; 2]| {
        let boxed = {
            let d = [(q[0] - 95.0).abs() - 5.0, (q[1] + 2.0).abs() - 3.0];
            (d[0].max(0.0).powi(2) + d[1].max(0.0).powi(2)).sqrt() + d[0].max(d[1]).min(0.0)
        };
        wall(q).min(square(q)).min(boxed)
    };
    let spec = r#"{"dim": 2, "dt": 0.5, "vehicle": {"type": "double_integrator"},
        "target": {"position": [300.0, 0.0], "safe_radius": 5.0},
        "obstacles": [{"type": "wall", "points": [[20, 0], [40, 0]], "thickness": 1.0},
                      {"type": "polygon", "vertices": [[60, -5], [70, -5], [70, 5], [60, 5]]},
                      {"type": "box", "min": [90, -5], "max": [100, 1]}],
        "terms": [{"type": "damping", "c2_gamma": 0.0}],
        "safety": {"separation": 0.1, "clearance": 0.8}}"#;
    let spec = WorldSpec::from_json(spec).unwrap();
    // Lanes above the obstacles (the wall's top at 0.5, the square's at 5, the box's at 1) and below.
    let lanes = [1.25, 1.35, 1.5, 2.2, 5.7, 5.9, -1.25, -1.4, -8.7, -8.9];
    let q0: Vec<f64> = lanes.iter().flat_map(|&y| [0.0, y]).collect();
    let p0: Vec<f64> = lanes.iter().flat_map(|_| [1.4, 0.0]).collect();
    let mut sim = Simulation::new(World::<2>::new(&spec).unwrap(), &q0, &p0).unwrap();
    sim.advance(200, 10, &mut Frames::default());
    let m = sim.metrics();
    for (i, &y) in lanes.iter().enumerate() {
        // Contacts along the straight path x from 0 to 140 m: entries into clearance < 0.8 m.
        let (mut inside, mut contacts) = (false, 0);
        for k in 0..=140_000 {
            let now = clearance([k as f64 * 1e-3, y]) < 0.8;
            contacts += (now && !inside) as u64;
            inside = now;
        }
        assert_eq!(m.agents[i].obstacle_collisions, contacts, "lane y = {y}");
    }
    assert!(m.agents.iter().any(|a| a.obstacle_collisions > 0));
    assert!(m.agents.iter().any(|a| a.obstacle_collisions == 0));
}

/// The series are reported in order under their names (with units), the navigation error only when it
/// has values.
#[test]
fn series_are_reported_by_their_columns() {
    let mut series = shoal_core::metrics::Series::default();
    let empty = concat!(
        r#"{"t":[],"min_clearance_m":[],"min_separation_m":[],"components":[],"#,
        r#""deviation_energy_m2":[],"arrived":[],"order":[],"close_pairs":[],"connectivity":[],"#,
        r#""collisions":[]}"#
    );
    assert_eq!(serde_json::to_string(&series).unwrap(), empty);
    series.components.push(2);
    series.collisions.push(3);
    series.navigation_error.push(0.25);
    let json = serde_json::to_string(&series).unwrap();
    assert!(json.contains(r#""components":[2],"#), "{json}");
    assert!(
        json.ends_with(r#""collisions":[3],"navigation_error_m":[0.25]}"#),
        "{json}"
    );
}
