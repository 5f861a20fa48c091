//! `Stepper`: step-by-step simulation of a `Simulation` spec (paper §2–3), for
//! interactive use and for controllers written in Python.

use std::sync::Arc;

use numpy::{IntoPyArray, PyArray1};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};

use crate::conversion::{stats_dict, trajectory_dict};
use crate::error::py;
use crate::simulation::{base_record, Simulation};
use pipe_core::run::{Trajectory, CHECK_EVERY};
use pipe_core::spec as core;
use pipe_core::step::{Snapshot, Stepper as CoreStepper};

/// Step-by-step simulation of a spec. See `pipeflow.Stepper`.
#[pyclass(module = "pipeflow._core", name = "Stepper")]
pub struct Stepper {
    inner: CoreStepper,
    sim: Arc<core::Simulation>,
    /// The Python spec (for pickling).
    spec: Py<Simulation>,
}

impl Stepper {
    /// a_g at the end of the next step: the given value, else the spec's record, else 0.
    fn base_acc(&self, given: Option<f64>) -> PyResult<f64> {
        if let Some(a) = given {
            return Ok(a);
        }
        let k = self.inner.stats().steps + 1;
        match base_record(&self.sim) {
            Some(b) if k < b.len() => Ok(b[k]),
            Some(b) => py(Err(pipe_core::Error::invalid(
                "base_acceleration",
                "None",
                format!(
                    "a value for step {k}: the simulation's record holds a_g up to step {} only",
                    b.len() - 1
                ),
            ))),
            None => Ok(0.0),
        }
    }
}

/// Rebuilds a pickled `Stepper`: a fresh stepper of `simulation`, then its state.
#[pyfunction]
pub fn _stepper_from_snapshot(
    py_: Python<'_>,
    simulation: Bound<'_, Simulation>,
    floats: numpy::PyReadonlyArray1<'_, f64>,
    ints: numpy::PyReadonlyArray1<'_, u64>,
) -> PyResult<Stepper> {
    let sim = simulation.get().inner.clone();
    let mut inner = py(py_.detach(|| CoreStepper::new(&sim)))?;
    let snap = Snapshot {
        floats: floats.as_slice()?.to_vec(),
        ints: ints.as_slice()?.to_vec(),
    };
    py(inner.restore(&snap))?;
    Ok(Stepper {
        inner,
        sim,
        spec: simulation.unbind(),
    })
}

#[pymethods]
impl Stepper {
    #[new]
    fn new(py_: Python<'_>, simulation: Bound<'_, Simulation>) -> PyResult<Self> {
        let sim = simulation.get().inner.clone();
        let inner = py(py_.detach(|| CoreStepper::new(&sim)))?;
        Ok(Stepper {
            inner,
            sim,
            spec: simulation.unbind(),
        })
    }
    /// Advance one step; `base_acceleration` is a_g at the end of the step [m/s²] (None:
    /// the simulation's record, or 0 without one); `moment` (r values [N·m]) prescribes
    /// this step's moments (the command of an explicit law, through its actuator model).
    #[pyo3(signature = (base_acceleration = None, moment = None))]
    fn step(
        &mut self,
        base_acceleration: Option<f64>,
        moment: Option<Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        let a = self.base_acc(base_acceleration)?;
        match &moment {
            None => py(self.inner.step(a)),
            Some(m) => {
                let f = crate::conversion::f64_vec_arg("moment", m)?;
                if self.inner.control().is_none() {
                    return py(Err(pipe_core::Error::invalid(
                        "moment",
                        format!("{f:?}"),
                        "None for a simulation without control (a Control names the actuators)",
                    )));
                }
                py(self.inner.step_with(a, Some(&f)))
            }
        }
    }
    /// The measurement ỹ_k of an explicit law's sensors at the current level (empty
    /// without one).
    #[getter]
    fn measurement<'py>(&self, py_: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.inner.measurement().to_vec().into_pyarray(py_)
    }
    /// An independent copy (the same state, bit for bit).
    fn __copy__(&self, py_: Python<'_>) -> Self {
        Stepper {
            inner: self.inner.clone(),
            sim: self.sim.clone(),
            spec: self.spec.clone_ref(py_),
        }
    }
    fn __deepcopy__(&self, py_: Python<'_>, _memo: &Bound<'_, PyAny>) -> Self {
        self.__copy__(py_)
    }
    /// Pickles as the simulation and a snapshot of the state.
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyTuple>> {
        let py_ = slf.py();
        let me = slf.borrow();
        let snap = me.inner.snapshot();
        let module = py_.import("pipeflow._core")?;
        let sim = me.spec.bind(py_).clone().into_any();
        let args = PyTuple::new(
            py_,
            [
                sim,
                snap.floats.into_pyarray(py_).into_any(),
                snap.ints.into_pyarray(py_).into_any(),
            ],
        )?;
        PyTuple::new(
            py_,
            [module.getattr("_stepper_from_snapshot")?, args.into_any()],
        )
    }

    /// Advance `n_steps` steps without the GIL (Ctrl-C checked every 64 steps); returns
    /// the samples after each step (the spec's channels, every step).
    fn run<'py>(&mut self, py_: Python<'py>, n_steps: usize) -> PyResult<Bound<'py, PyDict>> {
        let mut acc = Vec::with_capacity(n_steps);
        let k0 = self.inner.stats().steps;
        for k in 0..n_steps {
            acc.push(match base_record(&self.sim) {
                Some(b) if k0 + k + 1 < b.len() => b[k0 + k + 1],
                Some(_) => return self.base_acc(None).map(|_| unreachable!()),
                None => 0.0,
            });
        }
        let mut record = self.sim.record;
        record.every = 1;
        let inner = &mut self.inner;
        let mut tr = py(Trajectory::new(inner, &record, n_steps))?;
        let res = py_.detach(|| -> PyResult<()> {
            for (k, a) in acc.iter().enumerate() {
                if k % CHECK_EVERY == CHECK_EVERY - 1 {
                    Python::attach(|p| p.check_signals())?;
                }
                py(inner.step(*a))?;
                tr.record(inner);
            }
            Ok(())
        });
        res?;
        trajectory_dict(py_, tr)
    }
    /// The current sample as a one-row trajectory dict.
    fn sample<'py>(&self, py_: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let mut tr = py(Trajectory::new(&self.inner, &self.sim.record, 1))?;
        tr.record(&self.inner);
        trajectory_dict(py_, tr)
    }
    #[getter]
    fn t(&self) -> f64 {
        self.inner.t()
    }
    #[getter]
    fn dt(&self) -> f64 {
        self.inner.dt()
    }
    #[getter]
    fn displacement<'py>(&self, py_: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.inner.displacement().to_vec().into_pyarray(py_)
    }
    #[getter]
    fn velocity<'py>(&self, py_: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.inner.velocity().to_vec().into_pyarray(py_)
    }
    #[getter]
    fn acceleration<'py>(&self, py_: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.inner.acceleration().to_vec().into_pyarray(py_)
    }
    #[getter]
    fn control_input<'py>(&self, py_: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.inner.control_input().to_vec().into_pyarray(py_)
    }
    #[getter]
    fn sample_cost(&self) -> f64 {
        self.inner.sample_cost()
    }
    #[getter]
    fn energy(&self) -> f64 {
        self.inner.energy()
    }
    #[getter]
    fn initial_tip_force(&self) -> f64 {
        self.inner.initial_tip_force()
    }
    #[getter]
    fn stats<'py>(&self, py_: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        stats_dict(py_, self.inner.stats())
    }
}
