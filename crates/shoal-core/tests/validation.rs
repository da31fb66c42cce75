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
