use shoal_core::{Frames, Simulation, World, WorldSpec};
fn main() {
    let steps: u64 = std::env::args().nth(1).unwrap().parse().unwrap();
    let spec = WorldSpec::from_json(&std::fs::read_to_string("/tmp/w.json").unwrap()).unwrap();
    let read = |f: &str| -> Vec<f64> {
        std::fs::read_to_string(f)
            .unwrap()
            .lines()
            .map(|l| l.trim().parse().unwrap())
            .collect()
    };
    let (q, p) = (read("/tmp/q.txt"), read("/tmp/p.txt"));
    let world = World::<2>::new(&spec).unwrap();
    let mut sim = Simulation::new(world, &q, &p).unwrap();
    let mut frames = Frames::default();
    let t = std::time::Instant::now();
    sim.advance(steps, steps, &mut frames);
    println!(
        "{:.1} ns/agent-step",
        t.elapsed().as_secs_f64() * 1e9 / (q.len() / 2) as f64 / steps as f64
    );
}
