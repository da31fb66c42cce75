//! `shoal._core.Simulation`: a running simulation of a world, advanced a chunk of steps at a time.

use crate::convert::{array3, by_dim, flat, report, to_py, with_threads, ByDim};
use crate::world::World;
use numpy::IntoPyArray;
use numpy::PyReadonlyArray2;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use shoal_core::Frames;

/// A running simulation of a world from positions and velocities (N, D).
#[pyclass(module = "shoal._core")]
pub struct Simulation {
    inner: ByDim<shoal_core::Simulation<2>, shoal_core::Simulation<3>>,
    dim: usize,
}

#[pymethods]
impl Simulation {
    #[new]
    fn new(
        world: &World,
        q: PyReadonlyArray2<'_, f64>,
        p: PyReadonlyArray2<'_, f64>,
    ) -> PyResult<Self> {
        let dim = world.dim;
        let (q, p) = (flat(&q, dim, "q")?, flat(&p, dim, "p")?);
        let inner = match &world.inner {
            ByDim::D2(w) => ByDim::D2(shoal_core::Simulation::new(w.clone(), q, p).map_err(to_py)?),
            ByDim::D3(w) => ByDim::D3(shoal_core::Simulation::new(w.clone(), q, p).map_err(to_py)?),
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
        // What the call would record is checked before anything is allocated.
        let (from, agents, moving) = by_dim!(&*inner, s => (
            s.step_count(),
            s.positions().len(),
            if s.world().has_moving_obstacles() { s.world().obstacles.len() } else { 0 },
        ));
        shoal_core::sink::check_recording(from, steps, record_every, agents, moving, self.dim)
            .map_err(to_py)?;
        let (frames, n, m) = py.detach(|| {
            with_threads(threads, || {
                let mut frames = Frames::default();
                let (n, m) = by_dim!(inner, s => {
                    s.advance(steps, record_every, &mut frames);
                    (s.positions().len(), s.world().obstacles.len())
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

    /// Why the engine's numeric guard stopped the run, if it did: a dict of ``auv`` (from 0), ``step``,
    /// ``t`` (s), ``quantity`` ("position", "velocity", "control" or "crowding"), ``value`` (text) and ``cause``;
    /// else None. A stopped run advances no further.
    #[getter]
    fn divergence<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyAny>>> {
        by_dim!(&self.inner, s => s.divergence().map(|d| report(py, d)).transpose())
    }

    /// Time (s).
    #[getter]
    fn time(&self) -> f64 {
        by_dim!(&self.inner, s => s.time())
    }

    #[getter]
    fn step(&self) -> u64 {
        by_dim!(&self.inner, s => s.step_count())
    }

    /// Ordered neighbour pairs (i, j) within the proximity range at the current state.
    #[getter]
    fn neighbour_pairs(&self) -> usize {
        by_dim!(&self.inner, s => s.neighbours().pair_count())
    }

    /// The guidance's plan for the starts, as `World.plan` gives it, with `replans` (plans after the
    /// first); None without guidance.
    fn guidance<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyAny>>> {
        by_dim!(&self.inner, s => s.report().guidance.map(|g| report(py, &g)).transpose())
    }

    /// How many steps searched the neighbour candidates anew (the others only filtered them).
    #[getter]
    fn neighbour_rebuilds(&self) -> u64 {
        by_dim!(&self.inner, s => s.neighbour_rebuilds())
    }

    /// The run's measures so far and each feature's report (shoal-core's `RunReport`): `agents`
    /// (per-AUV arrays), the collisions, the swarm's closest pair, `series` (one value per recorded
    /// frame), and `escape`, `guidance` (as `Simulation.guidance`), `acoustic` and `navigation` when the
    /// world has them.
    fn metrics<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        by_dim!(&self.inner, s => {
            // The series, most of the report, go to their arrays in one copy each, in their place.
            let out = report(py, &s.report_without_series())?;
            out.set_item("series", crate::report::series(py, &s.metrics().series)?)?;
            Ok(out)
        })
    }
}
