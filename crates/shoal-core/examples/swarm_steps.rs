//! Times the paper's control law on a square lattice of N agents, in pure Rust.
//!
//!     cargo run --release --example swarm_steps -- [N] [STEPS]
//!
//! Prints ns per agent-step and neighbours per agent. The run is deterministic, so
//! `valgrind --tool=callgrind` on it gives repeatable instruction counts for comparing two builds.

use shoal_core::{Frames, Simulation, World, WorldSpec};

fn main() {
    let args: Vec<usize> = std::env::args()
        .skip(1)
        .map(|a| a.parse().expect("N and STEPS are integers"))
        .collect();
    let n = args.first().copied().unwrap_or(10_000);
    let steps = args.get(1).copied().unwrap_or(20);
    let columns = (n as f64).sqrt().ceil() as usize;
    let spacing = 7.0;
    let width = spacing * (columns - 1) as f64;
    let obstacles: Vec<String> = (0..200)
        .map(|k| {
            let (x, y) = (
                width + 20.0 + (k % 20) as f64 * 30.0,
                (k / 20) as f64 * 30.0,
            );
            format!(r#"{{"type": "disc", "centre": [{x}, {y}], "radius": 5.0}}"#)
        })
        .collect();
    let spec = format!(
        r#"{{"dim": 2, "dt": 0.02,
            "target": {{"position": [{t}, {t}], "safe_radius": 20.0}},
            "obstacles": [{obstacles}],
            "terms": [
              {{"type": "formation", "c1_alpha": 0.5, "c2_alpha": 1.4142135623730951, "epsilon": 0.1, "d": 7.0, "r": 12.6, "h": 0.2, "a": 5.0, "b": 5.0}},
              {{"type": "exponential_repulsion", "lambda": 50.0, "alpha_o": 1.0, "gamma": 2.0, "n": 2.0}},
              {{"type": "velocity_repulsion", "k_v": 4.0, "gamma": 2.0, "n": 2.0}},
              {{"type": "exponential_attraction", "lambda": 50.0, "alpha_g": 5.0, "beta": 0.5, "m": 2.0, "l_g": 150.0}},
              {{"type": "damping", "c2_gamma": 0.21081851067789195}}]}}"#,
        t = 2.0 * width + 150.0,
        obstacles = obstacles.join(",")
    );
    let world = World::<2>::new(&WorldSpec::from_json(&spec).unwrap()).unwrap();
    // A lattice with a small deterministic perturbation, so pairs are not all at equal distances.
    let q: Vec<f64> = (0..n)
        .flat_map(|i| {
            let wobble = 0.3 * ((i as f64 * 0.618_034).fract() - 0.5);
            [
                spacing * (i % columns) as f64 + wobble,
                spacing * (i / columns) as f64 - wobble,
            ]
        })
        .collect();
    let mut sim = Simulation::new(world, &q, &vec![0.0; 2 * n]).unwrap();
    let mut frames = Frames::default();
    let start = std::time::Instant::now();
    sim.advance(steps as u64, steps as u64, &mut frames);
    let seconds = start.elapsed().as_secs_f64();
    println!(
        "n = {n}, steps = {steps}: {:.1} ns per agent-step, {:.2} neighbours per agent",
        1e9 * seconds / (n * steps) as f64,
        sim.neighbours().pair_count() as f64 / n as f64
    );
}
