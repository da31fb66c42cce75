//! Python binding of shoal-core: conversions and error mapping only; every algorithm lives in the core.

use numpy::{
    IntoPyArray, PyArray1, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2,
    PyUntypedArrayMethods,
};
use pyo3::create_exception;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use shoal_core::control::Scratch;
use shoal_core::neighbors::{CellList, Neighbours};
use shoal_core::{potentials, Error, Frames, Vector, World, WorldSpec};

create_exception!(
    _core,
    ParameterError,
    PyValueError,
    "A value outside its valid range; args = (message, key, value, reason)."
);

fn to_py(err: Error) -> PyErr {
    match &err {
        Error::InvalidParameter { key, value, reason } => {
            ParameterError::new_err((err.to_string(), key.clone(), value.clone(), reason.clone()))
        }
        _ => PyValueError::new_err(err.to_string()),
    }
}

fn parse(world_json: &str) -> PyResult<WorldSpec> {
    WorldSpec::from_json(world_json).map_err(to_py)
}

/// Reads an (N, D) float64 array as a flat row-major slice, checking D.
fn flat<'a>(a: &'a PyReadonlyArray2<'_, f64>, dim: usize, name: &str) -> PyResult<&'a [f64]> {
    let shape = a.shape();
    if shape[1] != dim {
        return Err(PyValueError::new_err(format!(
            "{name} must have shape (N, {dim}), got {shape:?}"
        )));
    }
    a.as_slice()
        .map_err(|_| PyValueError::new_err(format!("{name} must be C-contiguous")))
}

fn vectors<const D: usize>(flat: &[f64]) -> Vec<Vector<D>> {
    flat.chunks_exact(D).map(Vector::from_slice).collect()
}

fn array3<'py>(py: Python<'py>, data: Vec<f64>, shape: [usize; 3]) -> PyResult<Bound<'py, PyAny>> {
    Ok(data.into_pyarray(py).reshape(shape)?.into_any())
}

/// Runs `f` on a rayon pool of `threads` threads, or on the global pool when None.
fn with_threads<T: Send>(threads: Option<usize>, f: impl FnOnce() -> T + Send) -> PyResult<T> {
    match threads {
        None => Ok(f()),
        Some(0) => Err(PyValueError::new_err("threads must be ≥ 1")),
        Some(n) => {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(n)
                .build()
                .map_err(|e| PyValueError::new_err(e.to_string()))?;
            Ok(pool.install(f))
        }
    }
}

enum AnySimulation {
    D2(shoal_core::Simulation<2>),
    D3(shoal_core::Simulation<3>),
}

macro_rules! with_sim {
    ($sim:expr, $s:ident => $body:expr) => {
        match $sim {
            AnySimulation::D2($s) => $body,
            AnySimulation::D3($s) => $body,
        }
    };
}

/// A running simulation of a world description (JSON) from positions and velocities (N, D).
#[pyclass(module = "shoal._core")]
struct Simulation {
    inner: AnySimulation,
    dim: usize,
}

#[pymethods]
impl Simulation {
    #[new]
    fn new(
        world_json: &str,
        q: PyReadonlyArray2<'_, f64>,
        p: PyReadonlyArray2<'_, f64>,
    ) -> PyResult<Self> {
        let spec = parse(world_json)?;
        let dim = spec.dim;
        let inner = match dim {
            2 => AnySimulation::D2(
                shoal_core::Simulation::new(
                    World::new(&spec).map_err(to_py)?,
                    flat(&q, 2, "q")?,
                    flat(&p, 2, "p")?,
                )
                .map_err(to_py)?,
            ),
            3 => AnySimulation::D3(
                shoal_core::Simulation::new(
                    World::new(&spec).map_err(to_py)?,
                    flat(&q, 3, "q")?,
                    flat(&p, 3, "p")?,
                )
                .map_err(to_py)?,
            ),
            d => return Err(to_py(Error::invalid("dim", d, "must be 2 or 3"))),
        };
        Ok(Simulation { inner, dim })
    }

    /// Advances `steps` steps; returns the frames taken: step (F,), t (F,) s, q (F, N, D) m,
    /// p (F, N, D) m/s, u (F, N, D) m/s², and, when some obstacle moves, obstacles (F, M, D) m: every
    /// obstacle's anchor. The GIL is released while it runs.
    #[pyo3(signature = (steps, record_every = 1, threads = None))]
    fn advance<'py>(
        &mut self,
        py: Python<'py>,
        steps: u64,
        record_every: u64,
        threads: Option<usize>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let inner = &mut self.inner;
        let (frames, n, m) = py.detach(|| {
            with_threads(threads, || {
                let mut frames = Frames::default();
                let (n, m) = with_sim!(inner, s => {
                    s.advance(steps, record_every, &mut frames);
                    (s.positions().len(), s.world().controller.obstacles().len())
                });
                (frames, n, m)
            })
        })?;
        let f = frames.len();
        let out = PyDict::new(py);
        if !frames.obstacles.is_empty() {
            out.set_item("obstacles", array3(py, frames.obstacles, [f, m, self.dim])?)?;
        }
        out.set_item("step", frames.step.into_pyarray(py))?;
        out.set_item("t", frames.t.into_pyarray(py))?;
        out.set_item("q", array3(py, frames.q, [f, n, self.dim])?)?;
        out.set_item("p", array3(py, frames.p, [f, n, self.dim])?)?;
        out.set_item("u", array3(py, frames.u, [f, n, self.dim])?)?;
        Ok(out)
    }

    #[getter]
    fn time(&self) -> f64 {
        with_sim!(&self.inner, s => s.time())
    }

    /// Ordered neighbour pairs (i, j) within the proximity range at the current state.
    #[getter]
    fn neighbour_pairs(&self) -> usize {
        with_sim!(&self.inner, s => s.neighbours().pair_count())
    }

    /// How many steps searched the neighbour candidates anew (the others only filtered them).
    #[getter]
    fn neighbour_rebuilds(&self) -> u64 {
        with_sim!(&self.inner, s => s.neighbour_rebuilds())
    }

    #[getter]
    fn step(&self) -> u64 {
        with_sim!(&self.inner, s => s.step_count())
    }

    /// The run's measures so far (see shoal-core `Metrics`), as NumPy arrays and floats.
    fn metrics<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let m = with_sim!(&self.inner, s => s.metrics().clone());
        let escape =
            with_sim!(&self.inner, s => s.escape().map(|e| (e.stalls.clone(), e.escapes.clone())));
        let acoustic = with_sim!(&self.inner, s => s
            .acoustic()
            .map(|a| (a.sent.clone(), a.received.clone(), a.lost.clone())));
        let out = PyDict::new(py);
        if let Some((sent, received, lost)) = acoustic {
            out.set_item("messages_sent", sent.into_pyarray(py))?;
            out.set_item("messages_received", received.into_pyarray(py))?;
            out.set_item("messages_lost", lost.into_pyarray(py))?;
        }
        if let Some((stalls, escapes)) = escape {
            out.set_item("stalls", stalls.into_pyarray(py))?;
            out.set_item("escapes", escapes.into_pyarray(py))?;
        }
        out.set_item(
            "min_clearance",
            m.per_agent(|a| a.min_clearance).into_pyarray(py),
        )?;
        out.set_item(
            "min_clearance_time",
            m.per_agent(|a| a.min_clearance_time).into_pyarray(py),
        )?;
        out.set_item(
            "min_clearance_obstacle",
            m.per_agent(|a| a.min_clearance_obstacle).into_pyarray(py),
        )?;
        out.set_item(
            "arrival_time",
            m.per_agent(|a| a.arrival_time).into_pyarray(py),
        )?;
        out.set_item(
            "path_length",
            m.per_agent(|a| a.path_length).into_pyarray(py),
        )?;
        out.set_item(
            "control_effort",
            m.per_agent(|a| a.control_effort).into_pyarray(py),
        )?;
        out.set_item("min_separation", m.min_separation)?;
        out.set_item("min_separation_time", m.min_separation_time)?;
        out.set_item("min_separation_pair", m.min_separation_pair)?;
        let s = m.series;
        out.set_item("series_t", s.t.into_pyarray(py))?;
        out.set_item("series_min_clearance", s.min_clearance.into_pyarray(py))?;
        out.set_item("series_min_separation", s.min_separation.into_pyarray(py))?;
        out.set_item("series_components", s.components.into_pyarray(py))?;
        out.set_item(
            "series_deviation_energy",
            s.deviation_energy.into_pyarray(py),
        )?;
        out.set_item("series_arrived", s.arrived.into_pyarray(py))?;
        Ok(out)
    }
}

enum AnyController {
    D2(shoal_core::Controller<2>),
    D3(shoal_core::Controller<3>),
}

/// The control law of a world description, for a vehicle loop: `u = control(q, p)` without simulating.
#[pyclass(module = "shoal._core")]
struct Controller {
    inner: AnyController,
    dim: usize,
    cells: CellList,
    neighbours: Neighbours,
    scratch2: Scratch<2>,
    scratch3: Scratch<3>,
}

fn compute<const D: usize>(
    c: &shoal_core::Controller<D>,
    cells: &mut CellList,
    neighbours: &mut Neighbours,
    scratch: &mut Scratch<D>,
    q: &[f64],
    p: &[f64],
) -> Vec<f64> {
    let (q, p) = (vectors::<D>(q), vectors::<D>(p));
    cells.build(&q, c.interaction_range(), neighbours);
    let mut u = vec![Vector::ZERO; q.len()];
    c.control(&q, &p, neighbours, scratch, &mut u);
    u.iter().flat_map(|v| v.0).collect()
}

impl Controller {
    fn set_time(&mut self, t: f64) -> PyResult<()> {
        if !t.is_finite() {
            return Err(PyValueError::new_err("t must be a finite time (s)"));
        }
        match &mut self.inner {
            AnyController::D2(c) => c.set_time(t),
            AnyController::D3(c) => c.set_time(t),
        }
        Ok(())
    }
}

#[pymethods]
impl Controller {
    #[new]
    fn new(world_json: &str) -> PyResult<Self> {
        let spec = parse(world_json)?;
        let inner = match spec.dim {
            2 => AnyController::D2(World::<2>::new(&spec).map_err(to_py)?.controller),
            3 => AnyController::D3(World::<3>::new(&spec).map_err(to_py)?.controller),
            d => return Err(to_py(Error::invalid("dim", d, "must be 2 or 3"))),
        };
        Ok(Controller {
            inner,
            dim: spec.dim,
            cells: CellList::default(),
            neighbours: Neighbours::default(),
            scratch2: Scratch::default(),
            scratch3: Scratch::default(),
        })
    }

    #[getter]
    fn dim(&self) -> usize {
        self.dim
    }

    /// Every obstacle's anchor (M, D) in m at time t (s) (see shoal-core's obstacle specs).
    #[pyo3(signature = (t = 0.0))]
    fn obstacle_anchors<'py>(&mut self, py: Python<'py>, t: f64) -> PyResult<Bound<'py, PyAny>> {
        self.set_time(t)?;
        let anchors: Vec<f64> = match &self.inner {
            AnyController::D2(c) => c.obstacles().iter().flat_map(|o| o.anchor.0).collect(),
            AnyController::D3(c) => c.obstacles().iter().flat_map(|o| o.anchor.0).collect(),
        };
        let m = anchors.len() / self.dim;
        Ok(anchors.into_pyarray(py).reshape([m, self.dim])?.into_any())
    }

    /// `(δ, n̂)` of every obstacle at points q (N, D) at time t (s): signed distances (N, M) in m,
    /// negative inside, and outward unit normals (N, M, D).
    #[pyo3(signature = (q, t = 0.0))]
    fn closest<'py>(
        &mut self,
        py: Python<'py>,
        q: PyReadonlyArray2<'_, f64>,
        t: f64,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
        self.set_time(t)?;
        let qs = flat(&q, self.dim, "q")?;
        fn all<const D: usize>(c: &shoal_core::Controller<D>, q: &[f64]) -> (Vec<f64>, Vec<f64>) {
            let (mut delta, mut normal) = (Vec::new(), Vec::new());
            for qi in vectors::<D>(q) {
                for o in c.obstacles() {
                    let n = o.closest(qi);
                    delta.push(n.delta);
                    normal.extend_from_slice(&n.normal.0);
                }
            }
            (delta, normal)
        }
        let (delta, normal, m) = match &self.inner {
            AnyController::D2(c) => {
                let (d, n) = all(c, qs);
                (d, n, c.obstacles().len())
            }
            AnyController::D3(c) => {
                let (d, n) = all(c, qs);
                (d, n, c.obstacles().len())
            }
        };
        let n = qs.len() / self.dim;
        Ok((
            delta.into_pyarray(py).reshape([n, m])?.into_any(),
            array3(py, normal, [n, m, self.dim])?,
        ))
    }

    /// Controls u (N, D) in m/s² for positions q (N, D) in m and velocities p (N, D) in m/s, with the
    /// obstacles where they are at time t (s).
    #[pyo3(signature = (q, p, t = 0.0))]
    fn control<'py>(
        &mut self,
        py: Python<'py>,
        q: PyReadonlyArray2<'_, f64>,
        p: PyReadonlyArray2<'_, f64>,
        t: f64,
    ) -> PyResult<Bound<'py, PyAny>> {
        self.set_time(t)?;
        let (qs, ps) = (flat(&q, self.dim, "q")?, flat(&p, self.dim, "p")?);
        if qs.len() != ps.len() {
            return Err(PyValueError::new_err("q and p must have the same shape"));
        }
        let n = qs.len() / self.dim;
        let u = match &self.inner {
            AnyController::D2(c) => compute(
                c,
                &mut self.cells,
                &mut self.neighbours,
                &mut self.scratch2,
                qs,
                ps,
            ),
            AnyController::D3(c) => compute(
                c,
                &mut self.cells,
                &mut self.neighbours,
                &mut self.scratch3,
                qs,
                ps,
            ),
        };
        Ok(u.into_pyarray(py).reshape([n, self.dim])?.into_any())
    }

    /// Decentralised form: the control (D,) of one vehicle at q_i, p_i (D,) from the neighbour states it
    /// knows, neighbour_q and neighbour_p (K, D), at time t (s).
    #[pyo3(signature = (q_i, p_i, neighbour_q, neighbour_p, t = 0.0))]
    fn control_one<'py>(
        &mut self,
        py: Python<'py>,
        q_i: PyReadonlyArray1<'_, f64>,
        p_i: PyReadonlyArray1<'_, f64>,
        neighbour_q: PyReadonlyArray2<'_, f64>,
        neighbour_p: PyReadonlyArray2<'_, f64>,
        t: f64,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        self.set_time(t)?;
        let (qi, pi) = (q_i.as_slice()?, p_i.as_slice()?);
        if qi.len() != self.dim || pi.len() != self.dim {
            return Err(PyValueError::new_err(format!(
                "q_i and p_i must have shape ({},)",
                self.dim
            )));
        }
        let (nq, np) = (
            flat(&neighbour_q, self.dim, "neighbour_q")?,
            flat(&neighbour_p, self.dim, "neighbour_p")?,
        );
        if nq.len() != np.len() {
            return Err(PyValueError::new_err(
                "neighbour_q and neighbour_p must have the same shape",
            ));
        }
        let u: Vec<f64> = match &self.inner {
            AnyController::D2(c) => c
                .control_one(
                    Vector::from_slice(qi),
                    Vector::from_slice(pi),
                    &vectors(nq),
                    &vectors(np),
                )
                .0
                .to_vec(),
            AnyController::D3(c) => c
                .control_one(
                    Vector::from_slice(qi),
                    Vector::from_slice(pi),
                    &vectors(nq),
                    &vectors(np),
                )
                .0
                .to_vec(),
        };
        Ok(u.into_pyarray(py))
    }

    /// Each term's contribution (K, N, D), in the order of the world's terms, at time t (s).
    #[pyo3(signature = (q, p, t = 0.0))]
    fn control_by_term<'py>(
        &mut self,
        py: Python<'py>,
        q: PyReadonlyArray2<'_, f64>,
        p: PyReadonlyArray2<'_, f64>,
        t: f64,
    ) -> PyResult<Bound<'py, PyAny>> {
        self.set_time(t)?;
        let (qs, ps) = (flat(&q, self.dim, "q")?, flat(&p, self.dim, "p")?);
        let n = qs.len() / self.dim;
        fn by_term<const D: usize>(
            c: &shoal_core::Controller<D>,
            cells: &mut CellList,
            nb: &mut Neighbours,
            q: &[f64],
            p: &[f64],
        ) -> (usize, Vec<f64>) {
            let (q, p) = (vectors::<D>(q), vectors::<D>(p));
            cells.build(&q, c.interaction_range(), nb);
            let terms = c.control_by_term(&q, &p, nb);
            (
                terms.len(),
                terms.iter().flatten().flat_map(|v| v.0).collect(),
            )
        }
        let (k, data) = match &self.inner {
            AnyController::D2(c) => by_term(c, &mut self.cells, &mut self.neighbours, qs, ps),
            AnyController::D3(c) => by_term(c, &mut self.cells, &mut self.neighbours, qs, ps),
        };
        array3(py, data, [k, n, self.dim])
    }
}

/// Validates a world description and an initial state without running; raises ParameterError.
fn check<const D: usize>(spec: &WorldSpec, q: &[f64], p: &[f64]) -> PyResult<()> {
    let world = World::<D>::new(spec).map_err(to_py)?;
    world
        .check_state(&vectors::<D>(q), &vectors::<D>(p))
        .map_err(to_py)
}

#[pyfunction]
fn validate(
    world_json: &str,
    q: PyReadonlyArray2<'_, f64>,
    p: PyReadonlyArray2<'_, f64>,
) -> PyResult<()> {
    let spec = parse(world_json)?;
    match spec.dim {
        2 => check::<2>(&spec, flat(&q, 2, "q")?, flat(&p, 2, "p")?),
        3 => check::<3>(&spec, flat(&q, 3, "q")?, flat(&p, 3, "p")?),
        d => Err(to_py(Error::invalid("dim", d, "must be 2 or 3"))),
    }
}

/// Neighbour lists of the cell list (or the brute-force oracle) for positions q (N, D) and range r (m).
#[pyfunction]
#[pyo3(signature = (q, r, brute_force = false))]
fn neighbour_lists(
    q: PyReadonlyArray2<'_, f64>,
    r: f64,
    brute_force: bool,
) -> PyResult<Vec<Vec<u32>>> {
    fn lists<const D: usize>(q: &[f64], r: f64, brute_force: bool) -> Vec<Vec<u32>> {
        let q = vectors::<D>(q);
        let nb = if brute_force {
            Neighbours::brute_force(&q, r)
        } else {
            let mut nb = Neighbours::default();
            CellList::default().build(&q, r, &mut nb);
            nb
        };
        (0..q.len()).map(|i| nb.of(i).to_vec()).collect()
    }
    let dim = q.shape()[1];
    let data = q.as_slice()?;
    match dim {
        2 => Ok(lists::<2>(data, r, brute_force)),
        3 => Ok(lists::<3>(data, r, brute_force)),
        d => Err(PyValueError::new_err(format!(
            "q must have 2 or 3 columns, got {d}"
        ))),
    }
}

#[pyfunction]
fn sigma_norm(z: PyReadonlyArray1<'_, f64>, epsilon: f64) -> PyResult<f64> {
    let z = z.as_slice()?;
    Ok(potentials::sigma_norm_of_squared(
        z.iter().map(|x| x * x).sum(),
        epsilon,
    ))
}

#[pyfunction]
fn bump(z: f64, h: f64) -> f64 {
    potentials::bump(z, h)
}

#[pyfunction]
fn phi(z: f64, a: f64, b: f64) -> f64 {
    potentials::phi(z, a, b)
}

#[pyfunction]
fn phi_alpha(z: f64, epsilon: f64, d: f64, r: f64, h: f64, a: f64, b: f64) -> f64 {
    potentials::PairAction::new(epsilon, d, r, h, a, b).phi_alpha(z)
}

#[pyfunction]
fn psi_alpha(z: f64, epsilon: f64, d: f64, r: f64, h: f64, a: f64, b: f64) -> f64 {
    potentials::PairAction::new(epsilon, d, r, h, a, b).psi_alpha(z)
}

#[pyfunction]
fn phi_beta(z: f64, d_beta: f64, h: f64) -> f64 {
    potentials::phi_beta(z, d_beta, h)
}

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Simulation>()?;
    m.add_class::<Controller>()?;
    m.add("ParameterError", m.py().get_type::<ParameterError>())?;
    m.add_function(wrap_pyfunction!(validate, m)?)?;
    m.add_function(wrap_pyfunction!(neighbour_lists, m)?)?;
    m.add_function(wrap_pyfunction!(sigma_norm, m)?)?;
    m.add_function(wrap_pyfunction!(bump, m)?)?;
    m.add_function(wrap_pyfunction!(phi, m)?)?;
    m.add_function(wrap_pyfunction!(phi_alpha, m)?)?;
    m.add_function(wrap_pyfunction!(psi_alpha, m)?)?;
    m.add_function(wrap_pyfunction!(phi_beta, m)?)?;
    Ok(())
}
