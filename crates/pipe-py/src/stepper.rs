//! `Stepper`: step-by-step simulation of a `Simulation` spec (paper §2–3), for
//! interactive use and for controllers written in Python.

use std::sync::{Arc, Mutex, MutexGuard, TryLockError};
use std::time::Duration;

use numpy::{IntoPyArray, PyArray1};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};

use crate::conversion::{f64_vec_arg, opt_f64_arg, stats_dict, trajectory_dict, usize_arg};
use crate::error::py;
use crate::simulation::law_moments;
use crate::simulation::{base_record, Simulation};
use pipe_core::run::{Trajectory, CHECK_EVERY};
use pipe_core::spec as core;
use pipe_core::step::{Snapshot, Stepper as CoreStepper};

/// Step-by-step simulation of a spec. See `pipeflow.Stepper`.
///
/// The state sits behind a lock: a call from a second thread while `run` (which works
/// without the GIL) holds it waits for that run to finish (with the GIL released and
/// Ctrl-C honoured) instead of failing, so that no thread loses its steps.
#[pyclass(module = "pipeflow._core", name = "Stepper", frozen)]
pub struct Stepper {
    inner: Mutex<CoreStepper>,
    sim: Arc<core::Simulation>,
    /// The Python spec (for pickling).
    spec: Py<Simulation>,
}

/// How long a thread that waits for the state sleeps between looks (without the GIL).
const WAIT: Duration = Duration::from_millis(1);

impl Stepper {
    fn from_parts(inner: CoreStepper, sim: Arc<core::Simulation>, spec: Py<Simulation>) -> Self {
        Stepper {
            inner: Mutex::new(inner),
            sim,
            spec,
        }
    }

    /// The state, for this thread: while another thread's `run` holds it, waits without
    /// the GIL, checking for Ctrl-C between looks.
    fn state<'a>(&'a self, py_: Python<'_>) -> PyResult<MutexGuard<'a, CoreStepper>> {
        loop {
            match self.inner.try_lock() {
                Ok(g) => return Ok(g),
                // a panic cannot leave a step half done (a step is checked and applied whole)
                Err(TryLockError::Poisoned(e)) => return Ok(e.into_inner()),
                Err(TryLockError::WouldBlock) => {
                    py_.detach(|| std::thread::sleep(WAIT));
                    py_.check_signals()?;
                }
            }
        }
    }

    /// a_g at the end of the next step of `inner`: the given value, else the spec's
    /// record, else 0.
    fn base_acc(&self, inner: &CoreStepper, given: Option<f64>) -> PyResult<f64> {
        if let Some(a) = given {
            return Ok(a);
        }
        let k = inner.stats().steps + 1;
        match base_record(&self.sim) {
            Some(b) if k < b.len() => Ok(b[k]),
            Some(b) => Err(missing_base(k, b.len())),
            None => Ok(0.0),
        }
    }

    /// `n_steps` as a count whose samples (one per step, the spec's channels) fit in the
    /// spec's `max_record_bytes`: checked before anything is allocated.
    fn steps_arg(&self, n_steps: &Bound<'_, PyAny>) -> PyResult<usize> {
        let n = usize_arg("n_steps", n_steps)?;
        py(self.sim.check_samples("n_steps", n))?;
        Ok(n)
    }
}

/// The error for a step beyond the simulation's base-acceleration record.
fn missing_base(k: usize, len: usize) -> PyErr {
    py::<()>(Err(pipe_core::Error::invalid(
        "base_acceleration",
        "None",
        format!(
            "a value for step {k}: the simulation's record holds a_g up to step {} only",
            len - 1
        ),
    )))
    .unwrap_err()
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
    Ok(Stepper::from_parts(inner, sim, simulation.unbind()))
}

#[pymethods]
impl Stepper {
    #[new]
    fn new(py_: Python<'_>, simulation: Bound<'_, Simulation>) -> PyResult<Self> {
        let sim = simulation.get().inner.clone();
        let inner = py(py_.detach(|| CoreStepper::new(&sim)))?;
        Ok(Stepper::from_parts(inner, sim, simulation.unbind()))
    }
    /// Advance one step; `base_acceleration` is a_g at the end of the step [m/s²] (None:
    /// the simulation's record, or 0 without one); `moment` (r values [N·m]) prescribes
    /// this step's moments (the command of an explicit law, through its actuator model);
    /// without it, `law` (a callable `law(t, y)`, the Python controller) is called with
    /// the time and the measurement and its return value is the command.
    #[pyo3(signature = (base_acceleration = None, moment = None, law = None))]
    fn step(
        &self,
        py_: Python<'_>,
        base_acceleration: Option<Bound<'_, PyAny>>,
        moment: Option<Bound<'_, PyAny>>,
        law: Option<Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        let given = match &base_acceleration {
            Some(b) => opt_f64_arg("base_acceleration", b)?,
            None => None,
        };
        let mut inner = self.state(py_)?;
        let a = self.base_acc(&inner, given)?;
        let f = match (&moment, &law) {
            (Some(m), _) if !m.is_none() => Some(f64_vec_arg("moment", m)?),
            (_, Some(law)) if !law.is_none() => {
                let (t, y) = (inner.t(), inner.measurement().to_vec());
                let r = inner.control_input().len();
                drop(inner); // the law may look at this stepper
                let out = law.call1((t, y.into_pyarray(py_)))?;
                let f = law_moments(law, &out, r, t)?;
                inner = self.state(py_)?;
                Some(f)
            }
            _ => None,
        };
        match f {
            None => py(inner.step(a)),
            Some(f) => {
                if inner.control().is_none() {
                    return py(Err(pipe_core::Error::invalid(
                        "moment",
                        format!("{f:?}"),
                        "None for a simulation without control (a Control names the actuators)",
                    )));
                }
                py(inner.step_with(a, Some(&f)))
            }
        }
    }
    /// The measurement ỹ_k of an explicit law's sensors at the current level (empty
    /// without one).
    #[getter]
    fn measurement<'py>(&self, py_: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        Ok(self.state(py_)?.measurement().to_vec().into_pyarray(py_))
    }
    /// An independent copy (the same state, bit for bit).
    fn __copy__(&self, py_: Python<'_>) -> PyResult<Self> {
        let inner = self.state(py_)?.clone();
        Ok(Stepper::from_parts(
            inner,
            self.sim.clone(),
            self.spec.clone_ref(py_),
        ))
    }
    fn __deepcopy__(&self, py_: Python<'_>, _memo: &Bound<'_, PyAny>) -> PyResult<Self> {
        self.__copy__(py_)
    }
    /// Pickles as the simulation and a snapshot of the state.
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyTuple>> {
        let py_ = slf.py();
        let me = slf.get();
        let snap = me.state(py_)?.snapshot();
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

    /// `n_steps` as a count (an integer >= 0) whose samples fit in the simulation's
    /// `max_record_bytes`, or an `InvalidParameterError` naming it (what `run` checks
    /// first; the Python layer checks its own step loop with it).
    fn check_steps(&self, n_steps: &Bound<'_, PyAny>) -> PyResult<usize> {
        self.steps_arg(n_steps)
    }

    /// Advance `n_steps` steps without the GIL (Ctrl-C checked every 64 steps); returns
    /// the samples after each step (the spec's channels, every step). The count is
    /// checked against `max_record_bytes` and the base-acceleration record before
    /// anything is allocated or stepped.
    fn run<'py>(
        &self,
        py_: Python<'py>,
        n_steps: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let n_steps = self.steps_arg(n_steps)?;
        let mut guard = self.state(py_)?;
        let inner: &mut CoreStepper = &mut guard;
        let k0 = inner.stats().steps;
        let base = base_record(&self.sim);
        if let Some(b) = base {
            if k0 + n_steps >= b.len() {
                return Err(missing_base((k0 + 1).max(b.len()), b.len()));
            }
        }
        let mut record = self.sim.record;
        record.every = 1;
        let mut tr = py(Trajectory::new(inner, &record, n_steps))?;
        let res = py_.detach(|| -> PyResult<()> {
            for k in 0..n_steps {
                if k % CHECK_EVERY == CHECK_EVERY - 1 {
                    Python::attach(|p| p.check_signals())?;
                }
                let a = base.map_or(0.0, |b| b[k0 + k + 1]);
                py(inner.step(a))?;
                tr.record(inner);
            }
            Ok(())
        });
        res?;
        drop(guard);
        trajectory_dict(py_, tr)
    }
    /// The current sample as a one-row trajectory dict.
    fn sample<'py>(&self, py_: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let inner = self.state(py_)?;
        let mut tr = py(Trajectory::new(&inner, &self.sim.record, 1))?;
        tr.record(&inner);
        drop(inner);
        trajectory_dict(py_, tr)
    }
    #[getter]
    fn t(&self, py_: Python<'_>) -> PyResult<f64> {
        Ok(self.state(py_)?.t())
    }
    #[getter]
    fn dt(&self, py_: Python<'_>) -> PyResult<f64> {
        Ok(self.state(py_)?.dt())
    }
    #[getter]
    fn displacement<'py>(&self, py_: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        Ok(self.state(py_)?.displacement().to_vec().into_pyarray(py_))
    }
    #[getter]
    fn velocity<'py>(&self, py_: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        Ok(self.state(py_)?.velocity().to_vec().into_pyarray(py_))
    }
    #[getter]
    fn acceleration<'py>(&self, py_: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        Ok(self.state(py_)?.acceleration().to_vec().into_pyarray(py_))
    }
    #[getter]
    fn control_input<'py>(&self, py_: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        Ok(self.state(py_)?.control_input().to_vec().into_pyarray(py_))
    }
    #[getter]
    fn sample_cost(&self, py_: Python<'_>) -> PyResult<f64> {
        Ok(self.state(py_)?.sample_cost())
    }
    #[getter]
    fn energy(&self, py_: Python<'_>) -> PyResult<f64> {
        Ok(self.state(py_)?.energy())
    }
    #[getter]
    fn initial_tip_force(&self, py_: Python<'_>) -> PyResult<f64> {
        Ok(self.state(py_)?.initial_tip_force())
    }
    #[getter]
    fn stats<'py>(&self, py_: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let s = self.state(py_)?.stats();
        stats_dict(py_, s)
    }
}
