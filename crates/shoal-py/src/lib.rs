//! Python binding of shoal-core: conversions and error mapping only; every algorithm lives in the core.
//! One module per class (`world`, `simulation`, `environment`, `controller`), the free functions, and
//! the conversions they share.

mod controller;
mod convert;
mod environment;
mod functions;
mod report;
mod simulation;
mod world;

use pyo3::prelude::*;

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<world::World>()?;
    m.add_class::<simulation::Simulation>()?;
    m.add_class::<controller::Controller>()?;
    m.add_class::<environment::VecEnvironment>()?;
    m.add(
        "ParameterError",
        m.py().get_type::<convert::ParameterError>(),
    )?;
    m.add_function(wrap_pyfunction!(functions::neighbour_lists, m)?)?;
    m.add_function(wrap_pyfunction!(functions::vehicle_capability, m)?)?;
    m.add_function(wrap_pyfunction!(functions::check_environment, m)?)?;
    m.add_function(wrap_pyfunction!(functions::solve_program, m)?)?;
    m.add_function(wrap_pyfunction!(functions::schema, m)?)?;
    m.add_function(wrap_pyfunction!(functions::plans_made, m)?)?;
    Ok(())
}
