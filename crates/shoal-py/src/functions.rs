//! The binding's free functions: the engine's neighbour search, what a vehicle can do, environment check,
//! the safety filter's program and the count of plans made, for the scenario layer and the tests.

use crate::convert::{to_py, vectors};
use numpy::{PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use shoal_core::dynamics::{Vehicle, VehicleSpec};
use shoal_core::lp;
use shoal_core::neighbors::{CellList, Neighbours};
use shoal_core::{EnvironmentSpec, Vector};

/// Neighbour lists of the cell list (or the brute-force oracle) for positions q (N, D) and range r (m):
/// the tests hold the engine's search to brute force through it.
#[pyfunction]
#[pyo3(signature = (q, r, brute_force = false))]
pub fn neighbour_lists(
    q: PyReadonlyArray2<'_, f64>,
    r: f64,
    brute_force: bool,
) -> PyResult<Vec<Vec<u32>>> {
    fn lists<const D: usize>(q: &[f64], r: f64, brute_force: bool) -> PyResult<Vec<Vec<u32>>> {
        let q = vectors::<D>(q);
        let nb = if brute_force {
            Neighbours::brute_force(&q, r)
        } else {
            let mut nb = Neighbours::default();
            if let Some(crowd) = CellList::default().build(&q, r, &mut nb) {
                return Err(to_py(crowd.error()));
            }
            nb
        };
        Ok((0..q.len()).map(|i| nb.of(i).to_vec()).collect())
    }
    let dim = q.shape()[1];
    let data = q.as_slice()?;
    match dim {
        2 => lists::<2>(data, r, brute_force),
        3 => lists::<3>(data, r, brute_force),
        d => Err(PyValueError::new_err(format!(
            "q must have 2 or 3 columns, got {d}"
        ))),
    }
}

/// What the vehicle `vehicle_json` (a `[vehicle]` table in the engine's form) of dimension `dim`, with
/// the world's own speed limit `v_max` (m/s), can do (shoal-core's `Capability`): a dict of `braking`
/// and `a_max` (m/s², None for none), `v_max` (m/s or None), `lag` (s) and `heading` (None for a point
/// mass, else `surge` (m/s²), `turn_rate` (rad/s), `radius` (m), `steerage` and `loiter` (m/s),
/// `climb` (m/s²), `climb_rate` (m/s) and `astern` (m/s, the speed it may back at; 0: never)).
/// The scenario layer takes its defaults from it (the safety filter's, ORCA's top speed).
#[pyfunction]
#[pyo3(signature = (vehicle_json, dim, v_max = None))]
pub fn vehicle_capability<'py>(
    py: Python<'py>,
    vehicle_json: &str,
    dim: usize,
    v_max: Option<f64>,
) -> PyResult<Bound<'py, PyDict>> {
    let spec = VehicleSpec::from_json(vehicle_json).map_err(to_py)?;
    let c = Vehicle::new(&spec, dim, v_max)
        .map_err(to_py)?
        .capability(dim);
    let finite = |x: f64| x.is_finite().then_some(x);
    let out = PyDict::new(py);
    out.set_item("braking", finite(c.braking))?;
    out.set_item("a_max", finite(c.a_max))?;
    out.set_item("v_max", c.v_max)?;
    out.set_item("lag", c.lag)?;
    match c.heading {
        None => out.set_item("heading", py.None())?,
        Some(h) => {
            let heading = PyDict::new(py);
            heading.set_item("surge", h.surge)?;
            heading.set_item("turn_rate", h.turn_rate)?;
            heading.set_item("radius", h.radius)?;
            heading.set_item("steerage", h.steerage)?;
            heading.set_item("loiter", h.loiter)?;
            heading.set_item("climb", h.climb)?;
            heading.set_item("climb_rate", finite(h.climb_rate))?;
            heading.set_item("astern", h.astern)?;
            out.set_item("heading", heading)?;
        }
    }
    Ok(out)
}

/// Checks an environment description (shoal-core's `EnvironmentSpec`, JSON); raises ParameterError
/// naming `environment.<key>`.
#[pyfunction]
pub fn check_environment(spec_json: &str) -> PyResult<()> {
    EnvironmentSpec::from_json(spec_json)
        .and_then(|s| s.validate())
        .map_err(to_py)
}

/// The safety filter's program: the u (D) closest to `target` (D) with ‖u‖ ≤ `radius` and
/// `normals[k]·u ≤ offsets[k]` (normals (K, D), unit), the first `hard` of which must hold, with its
/// outcome ("feasible", "soft_relaxed", "hard_relaxed"; see the engine's lp module). The tests hold it
/// to a general conic solver through this.
#[pyfunction]
#[pyo3(signature = (normals, offsets, target, radius = f64::INFINITY, hard = 0))]
pub fn solve_program(
    normals: PyReadonlyArray2<'_, f64>,
    offsets: Vec<f64>,
    target: Vec<f64>,
    radius: f64,
    hard: usize,
) -> PyResult<(Vec<f64>, &'static str)> {
    fn solve<const D: usize>(
        normals: &[f64],
        offsets: &[f64],
        target: &[f64],
        radius: f64,
        hard: usize,
    ) -> (Vec<f64>, &'static str) {
        let constraints: Vec<lp::HalfSpace<D>> = vectors::<D>(normals)
            .into_iter()
            .zip(offsets)
            .map(|(normal, &offset)| lp::HalfSpace { normal, offset })
            .collect();
        let (u, outcome) = lp::solve(&constraints, hard, radius, Vector::from_slice(target));
        let name = match outcome {
            lp::Outcome::Feasible => "feasible",
            lp::Outcome::SoftRelaxed => "soft_relaxed",
            lp::Outcome::HardRelaxed => "hard_relaxed",
        };
        (u.0.to_vec(), name)
    }
    let dim = normals.shape()[1];
    if normals.shape()[0] != offsets.len() || target.len() != dim || hard > offsets.len() {
        return Err(PyValueError::new_err(format!(
            "normals ({}, {dim}), offsets ({}), target ({}) and hard = {hard} do not agree",
            normals.shape()[0],
            offsets.len(),
            target.len()
        )));
    }
    let data = normals.as_slice()?;
    match dim {
        2 => Ok(solve::<2>(data, &offsets, &target, radius, hard)),
        3 => Ok(solve::<3>(data, &offsets, &target, radius, hard)),
        d => Err(PyValueError::new_err(format!(
            "normals must have 2 or 3 columns, got {d}"
        ))),
    }
}

/// How many plans (guidance's grids and fields: first plans, replans, closures, checks) the engine has
/// made in this process: the tests count them to hold a run to planning once.
#[pyfunction]
pub fn plans_made() -> u64 {
    shoal_core::planning::plans_made()
}

/// The JSON Schema (text) of the engine's world and environment descriptions, as the engine reads them:
/// `{"world": ..., "environment": ...}`.
#[pyfunction]
pub fn schema() -> String {
    shoal_core::schema().to_string()
}
