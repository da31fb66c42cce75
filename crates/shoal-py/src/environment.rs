//! `shoal._core.VecEnvironment`: B worlds of one scenario stepped together for reinforcement learning.

use crate::convert::{array3, by_dim, flat, flatten, pool, to_py, ByDim};
use crate::world::World;
use numpy::{
    IntoPyArray, PyArrayMethods, PyReadonlyArray2, PyReadonlyArray3, PyUntypedArrayMethods,
};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};
use shoal_core::{EnvironmentSpec, Vector};

/// B worlds of one scenario for reinforcement learning (shoal-core's `environment` module), stepped
/// together under given accelerations, in parallel across worlds, with auto-reset.
#[pyclass(module = "shoal._core")]
pub struct VecEnvironment {
    inner: ByDim<shoal_core::VecEnvironment<2>, shoal_core::VecEnvironment<3>>,
    dim: usize,
    /// A pool of the thread count asked for; None: rayon's global pool.
    pool: Option<rayon::ThreadPool>,
}

impl VecEnvironment {
    fn run<T: Send>(
        &mut self,
        py: Python<'_>,
        f2: impl FnOnce(&mut shoal_core::VecEnvironment<2>) -> T + Send,
        f3: impl FnOnce(&mut shoal_core::VecEnvironment<3>) -> T + Send,
    ) -> T {
        let (inner, pool) = (&mut self.inner, &self.pool);
        py.detach(|| {
            let work = || match inner {
                ByDim::D2(e) => f2(e),
                ByDim::D3(e) => f3(e),
            };
            match pool {
                Some(pool) => pool.install(work),
                None => work(),
            }
        })
    }

    fn sizes(&self) -> (usize, usize, usize) {
        by_dim!(&self.inner, e => (e.batch(), e.agents(), e.observation_size()))
    }

    fn per_world<'py, T: numpy::Element>(
        &self,
        py: Python<'py>,
        data: Vec<T>,
        agents: bool,
    ) -> PyResult<Bound<'py, PyAny>> {
        let (b, n, _) = self.sizes();
        let array = data.into_pyarray(py);
        Ok(if agents {
            array.reshape([b, n])?.into_any()
        } else {
            array.into_any()
        })
    }
}

fn vector_state<const D: usize>(
    e: &shoal_core::VecEnvironment<D>,
    part: impl Fn(&shoal_core::Simulation<D>) -> &[Vector<D>],
) -> Vec<f64> {
    (0..e.batch())
        .flat_map(|b| flatten(part(e.simulation(b))))
        .collect()
}

#[pymethods]
impl VecEnvironment {
    /// `batch` worlds of `world` from the start q, p (N, D) (m, m/s), with the environment description
    /// `spec_json` (shoal-core's `EnvironmentSpec`); `threads`: the pool's size (default: all cores).
    #[new]
    #[pyo3(signature = (world, q, p, spec_json, batch, threads = None))]
    fn new(
        world: &World,
        q: PyReadonlyArray2<'_, f64>,
        p: PyReadonlyArray2<'_, f64>,
        spec_json: &str,
        batch: usize,
        threads: Option<usize>,
    ) -> PyResult<Self> {
        let dim = world.dim;
        let (q, p) = (flat(&q, dim, "q")?, flat(&p, dim, "p")?);
        let spec = EnvironmentSpec::from_json(spec_json).map_err(to_py)?;
        let inner = match &world.inner {
            ByDim::D2(w) => {
                ByDim::D2(shoal_core::VecEnvironment::new(w, q, p, spec, batch).map_err(to_py)?)
            }
            ByDim::D3(w) => {
                ByDim::D3(shoal_core::VecEnvironment::new(w, q, p, spec, batch).map_err(to_py)?)
            }
        };
        Ok(VecEnvironment {
            inner,
            dim,
            pool: pool(threads)?,
        })
    }

    /// (B, N, D, O): worlds, AUVs per world, dimension, values observed per AUV.
    #[getter]
    fn shape(&self) -> (usize, usize, usize, usize) {
        let (b, n, o) = self.sizes();
        (b, n, self.dim, o)
    }

    /// Starts episode 0 of seeds[b] (B,) in every world b.
    fn reset(&mut self, py: Python<'_>, seeds: Vec<u64>) -> PyResult<()> {
        self.run(py, |e| e.reset(&seeds), |e| e.reset(&seeds))
            .map_err(to_py)
    }

    /// One action per AUV of every world, actions (B, N, D) m/s²; the GIL is released while it runs.
    /// Returns what it did, in one call: (observations (B, N, O), rewards, terminated, truncated,
    /// collisions, clearances, arrivals (as [`Self::outcome`] names them), and the final observations
    /// (B, N, O) if some episode ended, else None).
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        actions: PyReadonlyArray3<'_, f64>,
    ) -> PyResult<Bound<'py, PyTuple>> {
        let (b, n, _) = self.sizes();
        let shape = actions.shape();
        if shape != [b, n, self.dim] {
            return Err(PyValueError::new_err(format!(
                "actions must have shape (B, N, D) = ({b}, {n}, {}), got {shape:?}",
                self.dim
            )));
        }
        let a = actions
            .as_slice()
            .map_err(|_| PyValueError::new_err("actions must be C-contiguous"))?;
        self.run(py, |e| e.step(a), |e| e.step(a)).map_err(to_py)?;
        let o = self.sizes().2;
        by_dim!(&self.inner, e => {
            let ended = e.terminated().iter().zip(e.truncated()).any(|(&a, b)| a || b);
            let last = if ended {
                array3(py, e.final_observations(), [b, n, o])?
            } else {
                py.None().into_bound(py)
            };
            (
                array3(py, e.observations(), [b, n, o])?,
                self.per_world(py, e.rewards(), true)?,
                self.per_world(py, e.terminated(), false)?,
                self.per_world(py, e.truncated(), false)?,
                self.per_world(py, e.collisions(), true)?,
                self.per_world(py, e.clearances(), true)?,
                self.per_world(py, e.arrivals(), true)?,
                last,
            )
                .into_pyobject(py)
        })
    }

    /// What the control law commands (B, N, D) m/s² at every world's current state, as a run decides
    /// it (guidance, filter, escape), the worlds unchanged; given back as the next actions (with
    /// action_repeat 1), a world steps as the run does, bit for bit. The GIL is released while it runs.
    fn law_actions<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let (b, n, _) = self.sizes();
        let data = self.run(py, |e| e.law_actions(), |e| e.law_actions());
        array3(py, data, [b, n, self.dim])
    }

    /// Observations (B, N, O) at the worlds' current states.
    fn observations<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let (b, n, o) = self.sizes();
        let data = by_dim!(&self.inner, e => e.observations());
        array3(py, data, [b, n, o])
    }

    /// The last observations (B, N, O) of the episodes that ended in the last step (the current ones
    /// elsewhere).
    fn final_observations<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let (b, n, o) = self.sizes();
        let data = by_dim!(&self.inner, e => e.final_observations());
        array3(py, data, [b, n, o])
    }

    /// What the last step did: `rewards` (B, N), `collisions` (B, N) bool, `clearances` (B, N) m (the
    /// smallest during the action, +inf without obstacles), `arrivals` (B, N) bool (arrived in the episode
    /// the action ended or continued), `terminated` and `truncated` (B,) bool.
    fn outcome<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let out = PyDict::new(py);
        by_dim!(&self.inner, e => {
            out.set_item("rewards", self.per_world(py, e.rewards(), true)?)?;
            out.set_item("collisions", self.per_world(py, e.collisions(), true)?)?;
            out.set_item("clearances", self.per_world(py, e.clearances(), true)?)?;
            out.set_item("arrivals", self.per_world(py, e.arrivals(), true)?)?;
            out.set_item("terminated", self.per_world(py, e.terminated(), false)?)?;
            out.set_item("truncated", self.per_world(py, e.truncated(), false)?)?;
            Ok::<(), PyErr>(())
        })?;
        Ok(out)
    }

    /// Actions taken in each world's current episode (B,).
    fn episode_steps<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.per_world(py, by_dim!(&self.inner, e => e.episode_steps()), false)
    }

    /// Each world's (seed, episode number).
    fn episodes(&self) -> Vec<(u64, u64)> {
        by_dim!(&self.inner, e => e.episodes())
    }

    /// True positions (B, N, D) m of every world's AUVs.
    fn positions<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let (b, n, _) = self.sizes();
        let data = by_dim!(&self.inner, e => vector_state(e, |s| s.positions()));
        array3(py, data, [b, n, self.dim])
    }

    /// True velocities through the water (B, N, D) m/s.
    fn velocities<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let (b, n, _) = self.sizes();
        let data = by_dim!(&self.inner, e => vector_state(e, |s| s.velocities()));
        array3(py, data, [b, n, self.dim])
    }

    /// Each world's time (B,) s.
    fn times<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let t: Vec<f64> =
            by_dim!(&self.inner, e => (0..e.batch()).map(|b| e.simulation(b).time()).collect());
        self.per_world(py, t, false)
    }
}
