//! Global guidance: the navigation field measures ways, the ways keep the clearance, a start with no way
//! is found, and guided AUVs get out of a cul-de-sac that holds the paper's law.

use shoal_core::obstacles::Obstacle;
use shoal_core::planning::{length, region, Algorithm, GuidanceSpec, Plan};
use shoal_core::{Frames, Simulation, Vector, World, WorldSpec};

fn spec(clearance: f64, algorithm: Algorithm) -> GuidanceSpec {
    serde_json::from_value(serde_json::json!({"clearance": clearance, "algorithm": algorithm}))
        .unwrap()
}

fn plan(
    obstacles: &[Obstacle<2>],
    start: [f64; 2],
    target: [f64; 2],
    algorithm: Algorithm,
) -> Plan<2> {
    let s = spec(3.0, algorithm);
    let (q, g) = (Vector(start), Vector(target));
    Plan::new(
        &s,
        region(&s, obstacles, &[q], g, 10.0),
        obstacles,
        g,
        10.0,
        None,
    )
    .unwrap()
}

/// A U of discs open toward the start, its gaps (4 m) narrower than twice the clearance.
fn cul_de_sac() -> Vec<Obstacle<2>> {
    let mut discs: Vec<Obstacle<2>> = (0..6)
        .map(|k| Obstacle::disc(Vector([60.0 + 16.0 * k as f64, 120.0]), 6.0))
        .collect();
    for y in [104.0, 88.0] {
        discs.push(Obstacle::disc(Vector([60.0, y]), 6.0));
        discs.push(Obstacle::disc(Vector([140.0, y]), 6.0));
    }
    discs
}

#[test]
fn in_open_water_the_field_is_the_distance_to_the_target() {
    for algorithm in [Algorithm::FastMarching, Algorithm::Dijkstra] {
        let p = plan(&[], [0.0, 0.0], [200.0, 150.0], algorithm);
        let g = &p.grid;
        for i in (0..g.len()).step_by(997) {
            let d = (g.centre(i) - p.target).norm();
            let t = p.cost[i];
            // Fast marching errs by a few per cent at most; the 8-neighbour graph by up to 8 %.
            let tolerance = match algorithm {
                Algorithm::FastMarching => 0.03 * d + 2.0,
                Algorithm::Dijkstra => 0.085 * d + 2.0,
            };
            assert!(
                (t - d).abs() <= tolerance,
                "{algorithm:?}: T = {t}, distance {d}"
            );
        }
    }
}

#[test]
fn the_way_out_of_a_cul_de_sac_keeps_the_clearance() {
    let obstacles = cul_de_sac();
    for algorithm in [Algorithm::FastMarching, Algorithm::Dijkstra] {
        let p = plan(&obstacles, [100.0, 90.0], [100.0, 320.0], algorithm);
        assert!(p.reach(Vector([100.0, 90.0]), None).is_ok());
        let path = p.path(Vector([100.0, 90.0])).expect("a way");
        let astar = p.astar_path(Vector([100.0, 90.0])).expect("a way");
        for way in [&path, &astar] {
            // It leaves the U: longer than the straight line by going round an arm.
            assert!(length(way) > 230.0 + 2.0 * 30.0, "{}", length(way));
            for w in way.windows(2) {
                for k in 0..=100 {
                    let x = w[0] + (w[1] - w[0]) * (k as f64 / 100.0);
                    let delta = obstacles
                        .iter()
                        .map(|o| o.clearance(x))
                        .fold(f64::INFINITY, f64::min);
                    assert!(delta >= 3.0 - 1e-9, "{algorithm:?}: {delta} m at {:?}", x.0);
                }
            }
        }
        assert!((length(&path) - length(&astar)).abs() < 0.05 * length(&astar));
    }
}

#[test]
fn an_enclosed_target_has_no_way() {
    let ring: Vec<Obstacle<2>> = (0..72)
        .map(|k| {
            let a = k as f64 * std::f64::consts::TAU / 72.0;
            Obstacle::disc(
                Vector([200.0 + 60.0 * a.cos(), 200.0 + 60.0 * a.sin()]),
                3.0,
            )
        })
        .collect();
    let p = plan(&ring, [0.0, 0.0], [200.0, 200.0], Algorithm::FastMarching);
    assert!(p.reach(Vector([0.0, 0.0]), None).is_err());
    assert!(p.path(Vector([0.0, 0.0])).is_none());
    assert!(
        p.reach(Vector([210.0, 190.0]), None).is_ok(),
        "inside the ring the target is reachable"
    );
}

fn world(guidance: bool) -> World<2> {
    let discs: Vec<String> = cul_de_sac()
        .iter()
        .map(|o| {
            format!(
                r#"{{"type": "disc", "centre": {:?}, "radius": 6.0}}"#,
                o.anchor.0
            )
        })
        .collect();
    let guidance = if guidance {
        r#", "guidance": {"clearance": 3.0}"#
    } else {
        ""
    };
    let text = format!(
        r#"{{"dim": 2, "dt": 0.02, "target": {{"position": [100.0, 320.0], "safe_radius": 20.0}},
            "obstacles": [{}],
            "terms": [
              {{"type": "exponential_attraction", "lambda": 50.0, "alpha_g": 5.0, "beta": 0.5, "m": 2.0, "l_g": 150.0}},
              {{"type": "exponential_repulsion", "lambda": 50.0, "alpha_o": 1.0, "gamma": 2.0, "n": 2.0}},
              {{"type": "velocity_repulsion", "k_v": 4.0, "gamma": 2.0, "n": 2.0}},
              {{"type": "damping", "c2_gamma": 0.21}}]{guidance}}}"#,
        discs.join(",")
    );
    World::new(&WorldSpec::from_json(&text).unwrap()).unwrap()
}

#[test]
fn guided_auvs_leave_the_cul_de_sac_that_holds_the_paper_law() {
    let start = [97.0, 60.0, 103.0, 60.0];
    for (guided, arrives) in [(false, false), (true, true)] {
        let mut sim = Simulation::new(world(guided), &start, &[0.0; 4]).unwrap();
        sim.advance(15_000, 1000, &mut Frames::default());
        for a in &sim.metrics().agents {
            assert_eq!(!a.arrival_time.is_nan(), arrives, "guided: {guided}");
            assert!(a.min_clearance > 0.0);
        }
    }
}

#[test]
fn neighbours_either_side_of_a_ridge_are_led_round_one_side() {
    use shoal_core::neighbors::Neighbours;
    use shoal_core::planning::{Guidance, Setting};
    // A wall across the way, the target straight behind its middle: two ways of one length.
    let wall: shoal_core::obstacles::ObstacleSpec = serde_json::from_str(
        r#"{"type": "wall", "points": [[-60.0, 100.0], [60.0, 100.0]], "thickness": 2.0}"#,
    )
    .unwrap();
    let obstacles: Vec<Obstacle<2>> = shoal_core::obstacles::compile_obstacles::<2>(&[wall])
        .unwrap()
        .iter()
        .map(|o| o.at(0.0))
        .collect();
    let s = spec(3.0, Algorithm::FastMarching);
    let q = [Vector([-3.5, 90.0]), Vector([3.5, 90.0])];
    let target = Vector([0.0, 200.0]);
    let p = Plan::new(
        &s,
        region(&s, &obstacles, &q, target, 10.0),
        &obstacles,
        target,
        10.0,
        None,
    )
    .unwrap();
    // Alone, each would go round its own end.
    let (left, right) = (p.goal(q[0]).unwrap(), p.goal(q[1]).unwrap());
    assert!(left.0[0] < q[0].0[0] && right.0[0] > q[1].0[0]);
    // As neighbours, both take the way of the one whose way is shorter: round one end together.
    let setting = Setting {
        spec: &s,
        obstacles: &obstacles,
        law: None,
        safe_radius: 10.0,
        range: 8.4,
        moving: false,
        dt: 0.02,
    };
    let mut g = Guidance::new(&setting, &q, &[target; 2]).unwrap();
    let still = [Vector::ZERO; 2];
    g.update(
        1,
        (&q, &still),
        &obstacles,
        &Neighbours::brute_force(&q, 8.4),
    );
    let sides: Vec<bool> = q
        .iter()
        .zip(g.goals())
        .map(|(qi, goal)| goal.0[0] < qi.0[0])
        .collect();
    assert_eq!(sides[0], sides[1], "goals {:?}", g.goals());
    // Out of each other's range, each keeps its own.
    let far = [Vector([-20.0, 90.0]), Vector([20.0, 90.0])];
    g.update(
        2,
        (&far, &still),
        &obstacles,
        &Neighbours::brute_force(&far, 8.4),
    );
    assert!(g.goals()[0].0[0] < -20.0 && g.goals()[1].0[0] > 20.0);
}

/// A world flown by the paper's law (R1) with guidance at its defaults (clearance 2.8 m) but the cells' side
/// `resolution` (m), among `obstacles` (JSON), toward `target` (JSON).
fn paper_law_world<const D: usize>(obstacles: &str, target: &str, resolution: f64) -> World<D> {
    let text = format!(
        r#"{{"dim": {D}, "dt": 0.02, "target": {{"position": {target}, "safe_radius": 10.0}},
            "obstacles": [{obstacles}],
            "terms": [
              {{"type": "exponential_attraction", "lambda": 50.0, "alpha_g": 5.0, "beta": 0.5, "m": 2.0, "l_g": 150.0}},
              {{"type": "exponential_repulsion", "lambda": 50.0, "alpha_o": 1.0, "gamma": 2.0, "n": 2.0}},
              {{"type": "damping", "c2_gamma": 0.21}}],
            "guidance": {{"resolution": {resolution}, "clearance": 2.8}}}}"#
    );
    World::new(&WorldSpec::from_json(&text).unwrap()).unwrap()
}

/// The plan of `world` for `start` keeps its ways to where the law can fly, in one march: cells were
/// taken out; no free cell with a way is one where the push opposes the way by more than the ratio;
/// the start has a way; and (by fast marching) the field is bit for bit the one a plan made again over
/// the grid with those cells taken out from the start gives, so each cell was tested on the field it
/// keeps.
fn check_one_march<const D: usize>(world: &World<D>, start: Vector<D>) {
    let obstacles = world.obstacles_at(0.0);
    let law = world
        .flyability()
        .expect("guidance keeps its ways flyable by default");
    let target = world.law.target();
    for algorithm in [Algorithm::FastMarching, Algorithm::Dijkstra] {
        let mut s = world.guidance.clone().unwrap();
        s.algorithm = algorithm;
        let bounds = region(&s, &obstacles, &[start], target, world.safe_radius);
        let p = Plan::new(
            &s,
            bounds,
            &obstacles,
            target,
            world.safe_radius,
            Some(&law),
        )
        .unwrap();
        assert!(
            p.strained_cells > 0,
            "{algorithm:?}: the law takes out cells here"
        );
        let candidates = law.candidates(&p.grid, &obstacles, target, world.safe_radius);
        let against = law.against(&p.grid, (&p.cost, &p.steer), &candidates);
        assert!(
            against.is_empty(),
            "{algorithm:?}: {} cells the law cannot fly",
            against.len()
        );
        assert!(
            p.reach(start, Some((&law, &obstacles))).is_ok(),
            "{algorithm:?}"
        );
        if algorithm == Algorithm::FastMarching {
            let again = p.replanned(&obstacles);
            assert_eq!(again.grid.cells, p.grid.cells);
            let bits = |c: &[f64]| c.iter().map(|t| t.to_bits()).collect::<Vec<_>>();
            assert!(bits(&again.cost) == bits(&p.cost), "the same T");
            let steer =
                |s: &[[f32; D]]| s.iter().flatten().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert!(steer(&again.steer) == steer(&p.steer), "the same steering");
        }
    }
}

#[test]
fn ways_the_law_can_fly_are_planned_in_one_march_in_2d() {
    // A row of discs across the way, 10 m gaps between them: the paper's repulsion pushes harder there
    // than the attraction pulls.
    let discs: Vec<String> = (-3..=3)
        .map(|k| {
            format!(
                r#"{{"type": "disc", "centre": [{}, 100.0], "radius": 5.0}}"#,
                20 * k
            )
        })
        .collect();
    let world = paper_law_world::<2>(&discs.join(","), "[0.0, 250.0]", 1.0);
    check_one_march(&world, Vector([0.0, 0.0]));
}

#[test]
fn ways_the_law_can_fly_are_planned_in_one_march_in_3d() {
    // A water column 30 m deep, a barrier from the seabed up to 8 m under the surface.
    let obstacles = r#"{"type": "seabed", "depth": 30.0}, {"type": "surface"},
        {"type": "box", "min": [-30.0, 50.0, -35.0], "max": [30.0, 54.0, -8.0]}"#;
    let world = paper_law_world::<3>(obstacles, "[0.0, 110.0, -15.0]", 2.0);
    check_one_march(&world, Vector([0.0, 0.0, -15.0]));
}
