//! `pipeflow._core`: thin PyO3 bindings of `pipe-core` (no physics here).
//!
//! | module | what |
//! |---|---|
//! | [`conversion`] | typed argument extraction, arrays and dicts out |
//! | [`error`] | the one mapping of core errors to Python exceptions |
//! | [`pipe`] | `CorePipe`, `CoreControl`, the §4 data |
//! | [`linear`] | the linear model, stability, statics, closed loop |
//! | [`simulation`] | the `Simulation` spec and `run_simulations` |
//! | [`stepper`] | the step-by-step `Stepper` |
//!
//! Arrays cross as flat slices; shapes are (time, …) with time first.

mod conversion;
mod error;
mod linear;
mod pipe;
mod simulation;
mod stepper;

#[pyo3::pymodule]
mod _core {
    #[pymodule_export]
    use super::conversion::{_flag, _integer, _real, _reals, _rebuild, _text};
    #[pymodule_export]
    use super::error::{DivergenceError, InvalidParameterError, NoInstabilityError, SolverError};
    #[pymodule_export]
    use super::linear::{
        actuator_matrix, base_inertia, closed_loop, closed_loop_base, critical_flow_speed,
        deflection_with_tip_w, dense_guard, dimensionless_critical_speed,
        dimensionless_eigenvalues, dimensionless_stability_boundaries, discrete_plant, eigenvalues,
        global_matrices, modes, output_matrix, reduced_model, stability_boundaries,
        static_deflection,
    };
    #[pymodule_export]
    use super::pipe::{lin_tsai_1997, CoreControl, CorePipe};
    #[pymodule_export]
    use super::simulation::{
        accurate_differences, n_steps_for, run_external, run_simulations, Simulation,
    };
    #[pymodule_export]
    use super::stepper::{_stepper_from_snapshot, Stepper};
    use pyo3::prelude::*;

    #[pymodule_init]
    fn init(m: &Bound<'_, PyModule>) -> PyResult<()> {
        use pipe_core::control::law::{ControlLaw, Weighting};
        use pipe_core::model::assembly::Formulation;
        use pipe_core::model::params::{EndLoadKind, Inertia, Orientation};
        use pipe_core::numerics::corrector::Corrector;
        use pipe_core::numerics::newmark::Integrator;
        use pipe_core::spec::Record;
        use pyo3::types::PyTuple;
        super::conversion::init_numpy(m.py())?;
        m.add("__version__", env!("CARGO_PKG_VERSION"))?;
        // the names of each choice, as the core declares them (`named_enum!`)
        let names: [(&str, &[&str]); 10] = [
            ("FORMULATIONS", &Formulation::NAMES),
            ("INERTIAS", &Inertia::NAMES),
            ("ORIENTATIONS", &Orientation::NAMES),
            ("END_LOAD_KINDS", &EndLoadKind::NAMES),
            ("LAWS", &ControlLaw::NAMES),
            ("WEIGHTINGS", &Weighting::NAMES),
            ("INTEGRATORS", &Integrator::NAMES),
            ("CORRECTORS", &Corrector::NAMES),
            ("RECORD_CHANNELS", &Record::NAMES),
            ("SEARCH_METHODS", &pipe_core::linear::Method::NAMES),
        ];
        for (attr, list) in names {
            m.add(attr, PyTuple::new(m.py(), list)?)?;
        }
        Ok(())
    }
}
