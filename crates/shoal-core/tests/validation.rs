//! A world description with a value out of range is refused with the key that holds it.

use shoal_core::{Error, Simulation, World, WorldSpec};

fn paper_like(term: &str) -> String {
    format!(
        r#"{{"dim": 2, "dt": 0.02,
            "target": {{"position": [300.0, 300.0], "safe_radius": 20.0}},
            "obstacles": [{{"type": "disc", "centre": [80.0, 100.0], "radius": 5.0}}],
            "terms": [{term}]}}"#
    )
}

fn key_of(err: Error) -> String {
    match err {
        Error::InvalidParameter { key, .. } => key,
        other => panic!("expected InvalidParameter, got {other:?}"),
    }
}

#[test]
fn out_of_range_parameters_name_their_key() {
    let cases = [
        (
            r#"{"type": "formation", "c1_alpha": 1, "c2_alpha": 1, "epsilon": 0.1, "d": 9, "r": 8.4, "h": 0.2, "a": 5, "b": 5}"#,
            "terms[0].d",
        ),
        (
            r#"{"type": "formation", "c1_alpha": 1, "c2_alpha": 1, "epsilon": 0.1, "d": 7, "r": 8.4, "h": 0.2, "a": 6, "b": 5}"#,
            "terms[0].a",
        ),
        (
            r#"{"type": "exponential_repulsion", "lambda": 50, "alpha_o": 1, "gamma": 2, "n": 1.0}"#,
            "terms[0].n",
        ),
        (
            r#"{"type": "exponential_attraction", "lambda": 50, "alpha_g": 5, "beta": 0.5, "m": 2, "l_g": -1}"#,
            "terms[0].l_g",
        ),
        (
            r#"{"type": "damping", "c2_gamma": -0.1}"#,
            "terms[0].c2_gamma",
        ),
        (
            r#"{"type": "beta_agents", "c1_beta": 1, "c2_beta": 1, "d_prime": 4.2, "r_prime": 5, "h": 1.5}"#,
            "terms[0].h",
        ),
    ];
    for (term, key) in cases {
        let spec = WorldSpec::from_json(&paper_like(term)).unwrap();
        assert_eq!(key_of(World::<2>::new(&spec).unwrap_err()), key, "{term}");
    }
}

#[test]
fn an_agent_inside_an_obstacle_is_refused() {
    let spec =
        WorldSpec::from_json(&paper_like(r#"{"type": "damping", "c2_gamma": 0.1}"#)).unwrap();
    let world = World::<2>::new(&spec).unwrap();
    let err = Simulation::new(world, &[0.0, 0.0, 81.0, 101.0], &[0.0; 4])
        .err()
        .unwrap();
    assert_eq!(key_of(err), "agents.positions[1]");
}

#[test]
fn unknown_fields_are_refused() {
    let text = paper_like(r#"{"type": "damping", "c2_gamma": 0.1, "c3": 1}"#);
    assert!(matches!(WorldSpec::from_json(&text), Err(Error::Parse(_))));
}

fn world_with(dim: usize, obstacle: &str, vehicle: &str) -> String {
    let target = if dim == 2 {
        "[300.0, 300.0]"
    } else {
        "[300.0, 300.0, -10.0]"
    };
    format!(
        r#"{{"dim": {dim}, "dt": 0.02, {vehicle}
            "target": {{"position": {target}, "safe_radius": 20.0}},
            "obstacles": [{obstacle}],
            "terms": [{{"type": "damping", "c2_gamma": 0.1}}]}}"#
    )
}

fn key_of_world(dim: usize, text: &str) -> String {
    let spec = WorldSpec::from_json(text).unwrap();
    let err = if dim == 2 {
        World::<2>::new(&spec).err()
    } else {
        World::<3>::new(&spec).err()
    };
    key_of(err.expect("refused"))
}

#[test]
fn bad_shapes_and_vehicles_name_their_key() {
    let cases = [
        (
            2,
            r#"{"type": "box", "min": [0, 0], "max": [5, 0]}"#,
            "",
            "obstacles[0].max",
        ),
        (
            2,
            r#"{"type": "polygon", "vertices": [[0, 0], [1, 1]]}"#,
            "",
            "obstacles[0].vertices",
        ),
        (
            2,
            r#"{"type": "polygon", "vertices": [[0, 0], [4, 4], [4, 0], [0, 4]]}"#,
            "",
            "obstacles[0].vertices",
        ),
        (
            2,
            r#"{"type": "wall", "points": [[0, 0], [4, 4]], "thickness": 0}"#,
            "",
            "obstacles[0].thickness",
        ),
        (
            2,
            r#"{"type": "seabed", "depth": 30}"#,
            "",
            "obstacles[0].type",
        ),
        (
            3,
            r#"{"type": "polygon", "vertices": [[0, 0], [1, 0], [0, 1]]}"#,
            "",
            "obstacles[0].type",
        ),
        (
            3,
            r#"{"type": "pillar", "centre": [0, 0], "radius": -1}"#,
            "",
            "obstacles[0].radius",
        ),
        (
            3,
            r#"{"type": "pillar", "centre": [0, 0], "radius": 1, "z_min": 2, "z_max": 1}"#,
            "",
            "obstacles[0].z_max",
        ),
        (
            3,
            r#"{"type": "surface", "depth": -1}"#,
            "",
            "obstacles[0].depth",
        ),
        (
            2,
            r#"{"type": "disc", "centre": [0, 0], "radius": 1, "waypoints": [[1, 0, 0], [1, 5, 5]]}"#,
            "",
            "obstacles[0].waypoints[1]",
        ),
        (
            2,
            r#"{"type": "disc", "centre": [0, 0], "radius": 1, "velocity": [1, 0], "waypoints": [[0, 0, 0]]}"#,
            "",
            "obstacles[0].waypoints",
        ),
        (
            2,
            r#"{"type": "disc", "centre": [0, 0], "radius": 1}"#,
            r#""vehicle": {"type": "surge_yaw", "v_max": 2, "a_max": 1, "turn_rate_max": 0},"#,
            "vehicle.turn_rate_max",
        ),
        (
            3,
            r#"{"type": "seabed", "depth": 30}"#,
            r#""vehicle": {"type": "surge_yaw", "v_max": 2, "a_max": 1, "turn_rate_max": 0.3},"#,
            "vehicle.depth_rate_max",
        ),
        (
            2,
            r#"{"type": "disc", "centre": [0, 0], "radius": 1}"#,
            r#""v_max": 3, "vehicle": {"type": "double_integrator", "v_max": 3},"#,
            "vehicle.v_max",
        ),
    ];
    for (dim, obstacle, vehicle, key) in cases {
        assert_eq!(
            key_of_world(dim, &world_with(dim, obstacle, vehicle)),
            key,
            "{obstacle} {vehicle}"
        );
    }
}

#[test]
fn an_agent_inside_any_shape_is_refused() {
    for (obstacle, q) in [
        (
            r#"{"type": "box", "min": [0, 0], "max": [5, 5]}"#,
            [1.0, 1.0],
        ),
        (
            r#"{"type": "polygon", "vertices": [[0, 0], [6, 0], [0, 6]]}"#,
            [1.0, 1.0],
        ),
        (
            r#"{"type": "wall", "points": [[0, 0], [6, 0]], "thickness": 1}"#,
            [3.0, 0.2],
        ),
        (
            r#"{"type": "disc", "centre": [50, 50], "radius": 2, "waypoints": [[0, 1, 1], [9, 50, 50]]}"#,
            [1.5, 1.0],
        ),
    ] {
        let spec = WorldSpec::from_json(&world_with(2, obstacle, "")).unwrap();
        let world = World::<2>::new(&spec).unwrap();
        let err = Simulation::new(world, &[100.0, 100.0, q[0], q[1]], &[0.0; 4])
            .err()
            .unwrap();
        assert_eq!(key_of(err), "agents.positions[1]", "{obstacle}");
    }
}
