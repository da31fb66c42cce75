//! `shoal._core.World`: the compiled world of a world description, immutable, answering geometric
//! queries at any time.

use crate::convert::{array2, array3, by_dim, finite_time, flat, report, to_py, vectors, ByDim};
use numpy::{IntoPyArray, PyArray1, PyArrayMethods, PyReadonlyArray2};
use pyo3::prelude::*;
use shoal_core::obstacles::{nearest_surface, Geometry, Obstacle, Outline};
use shoal_core::{Error, WorldSpec};

/// The compiled world of a world description (JSON): immutable; answers geometric queries at any time.
#[pyclass(module = "shoal._core", frozen, weakref)]
pub struct World {
    pub inner: ByDim<shoal_core::World<2>, shoal_core::World<3>>,
    pub dim: usize,
}

impl World {
    /// Every obstacle where it is at time t (s).
    pub fn poses(&self, t: f64) -> ByDim<Vec<Obstacle<2>>, Vec<Obstacle<3>>> {
        match &self.inner {
            ByDim::D2(w) => ByDim::D2(w.obstacles_at(t)),
            ByDim::D3(w) => ByDim::D3(w.obstacles_at(t)),
        }
    }
}

#[pymethods]
impl World {
    #[new]
    fn new(world_json: &str) -> PyResult<Self> {
        let spec = WorldSpec::from_json(world_json).map_err(to_py)?;
        let inner = match spec.dim {
            2 => ByDim::D2(shoal_core::World::new(&spec).map_err(to_py)?),
            3 => ByDim::D3(shoal_core::World::new(&spec).map_err(to_py)?),
            d => return Err(to_py(Error::invalid("dim", d, "must be 2 or 3"))),
        };
        Ok(World {
            inner,
            dim: spec.dim,
        })
    }

    #[getter]
    fn dim(&self) -> usize {
        self.dim
    }

    /// Time step dt (s).
    #[getter]
    fn dt(&self) -> f64 {
        by_dim!(&self.inner, w => w.dt)
    }

    /// The neighbour search radius (m): the largest interaction range of the control law's terms.
    #[getter]
    fn interaction_range(&self) -> f64 {
        by_dim!(&self.inner, w => w.interaction_range)
    }

    /// Whether any obstacle moves.
    #[getter]
    fn has_moving_obstacles(&self) -> bool {
        by_dim!(&self.inner, w => w.has_moving_obstacles())
    }

    /// Checks an initial state, positions q and velocities p (N, D) in m and m/s (with a formation and
    /// guidance, its legs planned); raises ParameterError.
    fn check_state(
        &self,
        q: PyReadonlyArray2<'_, f64>,
        p: PyReadonlyArray2<'_, f64>,
    ) -> PyResult<()> {
        let (q, p) = (flat(&q, self.dim, "q")?, flat(&p, self.dim, "p")?);
        by_dim!(&self.inner, w => w.check_start(&vectors(q), &vectors(p))).map_err(to_py)
    }

    /// Every obstacle's reference radius R_ref (M,) in m.
    fn reference_radii<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let radii: Vec<f64> =
            by_dim!(&self.inner, w => w.obstacles.models.iter().map(|o| o.r_ref).collect());
        radii.into_pyarray(py)
    }

    /// Every obstacle's anchor (M, D) in m at time t (s), or as written when t is None (see shoal-core's
    /// obstacle specs): a drawing moves the shape as written by the difference.
    #[pyo3(signature = (t = None))]
    fn obstacle_anchors<'py>(
        &self,
        py: Python<'py>,
        t: Option<f64>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let anchors: Vec<f64> = match t {
            None => {
                by_dim!(&self.inner, w => w.obstacles.models.iter().flat_map(|o| o.anchor().0.to_vec()).collect())
            }
            Some(t) => {
                let t = finite_time(t)?;
                by_dim!(self.poses(t), o => o.iter().flat_map(|o| o.anchor.0.to_vec()).collect())
            }
        };
        let m = anchors.len() / self.dim;
        array2(py, anchors, [m, self.dim])
    }

    /// Obstacle k's surface as triangles when it is a bathymetry seabed, else None: the nodes (V, 3) in m
    /// and three node indices per triangle (T, 3), exactly the surface whose distance the engine takes.
    fn seabed_mesh<'py>(
        &self,
        py: Python<'py>,
        k: usize,
    ) -> PyResult<Option<(Bound<'py, PyAny>, Bound<'py, PyAny>)>> {
        let mesh =
            by_dim!(&self.inner, w => w.obstacles.models.get(k).and_then(|o| o.shape.mesh()));
        let Some((nodes, triangles)) = mesh else {
            return Ok(None);
        };
        let (v, t) = (nodes.len(), triangles.len());
        let triangles: Vec<i64> = triangles.iter().flatten().map(|&i| i64::from(i)).collect();
        Ok(Some((
            array2(py, nodes.into_iter().flatten().collect(), [v, 3])?,
            triangles.into_pyarray(py).reshape([t, 3])?.into_any(),
        )))
    }

    /// The plan of the world's guidance for starts q (N, D) in m, with the obstacles where they are at
    /// t = 0, as a dict (see the engine's `planning`): `reachable`, `reasons`, `path` (K, D),
    /// `path_length_m`, `planning_time_s` (the time of the grid, the field and the way), `cells`,
    /// `resolution_m`, `clearance_m`, `algorithm`. `algorithm` overrides the world's: "fast_marching",
    /// "dijkstra", or "astar" (one way from the start nearest the centre, no field: `reachable` None).
    #[pyo3(signature = (q, algorithm = None))]
    fn plan<'py>(
        &self,
        py: Python<'py>,
        q: PyReadonlyArray2<'_, f64>,
        algorithm: Option<&str>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let qs = flat(&q, self.dim, "q")?;
        let inner = &self.inner;
        let plan = py.detach(|| by_dim!(inner, w => w.plan(&vectors(qs), algorithm)));
        report(py, &plan.map_err(to_py)?)
    }

    /// The `cells` of the grid `plan` would plan on for starts q (N, D) (m), without planning.
    fn plan_cells(&self, q: PyReadonlyArray2<'_, f64>) -> PyResult<usize> {
        let qs = flat(&q, self.dim, "q")?;
        by_dim!(&self.inner, w => w.plan_cells(&vectors(qs))).map_err(to_py)
    }

    /// Whether every start q (N, D) (m) surely has a way to the target's safe area, as `plan` would
    /// find, without computing its field; False where only `plan` can tell (or without guidance).
    fn surely_reachable(&self, py: Python<'_>, q: PyReadonlyArray2<'_, f64>) -> PyResult<bool> {
        let qs = flat(&q, self.dim, "q")?;
        let inner = &self.inner;
        py.detach(|| by_dim!(inner, w => w.surely_reachable(&vectors(qs))))
            .map_err(to_py)
    }

    /// What the world's current allows AUVs starting at q (N, D) on their ways (see the engine's
    /// `headway`): `made_good_m_s` (N,), the least speed each can make good along its way (≤ 0: none),
    /// `at_m` (N, D) where, `current_m_s` (N,) the current there, `time_s` (N,) the way's time at the best
    /// speed, `no_way` (N,) whether its goal cannot be reached at all (a uniform current), and
    /// `top_speed_m_s`.
    fn headway<'py>(
        &self,
        py: Python<'py>,
        q: PyReadonlyArray2<'_, f64>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let qs = flat(&q, self.dim, "q")?;
        let inner = &self.inner;
        let headway =
            py.detach(|| by_dim!(inner, w => shoal_core::headway::headway(w, &vectors(qs))));
        report(py, &headway)
    }

    /// Every obstacle's outline, as written, in the view whose horizontal axis is coordinate `a` and
    /// vertical axis coordinate `b` (0 = x, 1 = y, 2 = z; m): for each obstacle a list of parts, each a
    /// dict with `kind` "circle" (`centre` (2,), `radius`), "polygon" (`points` (K, 2)) or "band" (`z`,
    /// `up`: a horizontal plane seen from the side, water above for +1, below for -1); empty where the
    /// view does not see it.
    #[pyo3(signature = (a = 0, b = 1))]
    fn outlines<'py>(&self, py: Python<'py>, a: usize, b: usize) -> PyResult<Bound<'py, PyAny>> {
        let outlines: Vec<Vec<Outline>> = by_dim!(&self.inner, w => w.obstacles.models.iter().map(|o| o.shape.outline(a, b)).collect());
        report(py, &outlines)
    }

    /// `(δ, n̂)` of every obstacle at points q (N, D) at time t (s): signed distances (N, M) in m,
    /// negative inside, and outward unit normals (N, M, D).
    #[pyo3(signature = (q, t = 0.0))]
    fn closest<'py>(
        &self,
        py: Python<'py>,
        q: PyReadonlyArray2<'_, f64>,
        t: f64,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
        let t = finite_time(t)?;
        let qs = flat(&q, self.dim, "q")?;
        let (delta, normal, m) = by_dim!(self.poses(t), obstacles => {
            let (mut delta, mut normal) = (Vec::new(), Vec::new());
            for qi in vectors(qs) {
                for o in &obstacles {
                    let n = o.closest(qi);
                    delta.push(n.delta);
                    normal.extend_from_slice(&n.normal.0);
                }
            }
            (delta, normal, obstacles.len())
        });
        let n = qs.len() / self.dim;
        Ok((
            array2(py, delta, [n, m])?,
            array3(py, normal, [n, m, self.dim])?,
        ))
    }

    /// The nearest obstacle surface to each point q (N, D) at time t (s): its signed distance (N,) in m
    /// (+inf without obstacles) and its index (N,) (-1 without obstacles).
    #[pyo3(signature = (q, t = 0.0))]
    fn nearest_obstacle<'py>(
        &self,
        py: Python<'py>,
        q: PyReadonlyArray2<'_, f64>,
        t: f64,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
        let t = finite_time(t)?;
        let qs = flat(&q, self.dim, "q")?;
        let (delta, index): (Vec<f64>, Vec<i64>) = by_dim!(self.poses(t), obstacles => vectors(qs)
            .into_iter()
            .map(|qi| {
                let (delta, k) = nearest_surface(&obstacles, qi);
                (delta, k.map_or(-1, |k| k as i64))
            })
            .unzip());
        Ok((
            delta.into_pyarray(py).into_any(),
            index.into_pyarray(py).into_any(),
        ))
    }

    /// The water velocity c(q, t) (N, D) in m/s at points q (N, D) at time t (s); zeros in still water.
    #[pyo3(signature = (q, t = 0.0))]
    fn current<'py>(
        &self,
        py: Python<'py>,
        q: PyReadonlyArray2<'_, f64>,
        t: f64,
    ) -> PyResult<Bound<'py, PyAny>> {
        let t = finite_time(t)?;
        let qs = flat(&q, self.dim, "q")?;
        let c: Vec<f64> = by_dim!(&self.inner, w => {
            let qs = vectors(qs);
            match &w.current {
                Some(current) => qs.iter().flat_map(|&qi| current.velocity(qi, t).0.to_vec()).collect(),
                None => vec![0.0; qs.len() * self.dim],
            }
        });
        let n = qs.len() / self.dim;
        array2(py, c, [n, self.dim])
    }
}
