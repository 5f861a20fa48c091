//! `Simulation`: the typed spec of one run (`pipe_core::spec::Simulation`), built
//! by `pipeflow.Simulation` (the one home of the defaults: this constructor has none),
//! and `run_simulations`, the one engine of whole runs: the runs go to the rayon pool on
//! a worker thread while this thread, holding the GIL only briefly, reports progress and
//! turns Ctrl-C into a cancellation of every run.

use std::sync::mpsc;
use std::sync::Arc;
use std::time::Duration;

use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};

use crate::conversion::{
    choice_arg, f64_arg, f64_array_arg, outcome_dict, reduce_with, text_arg, text_vec_arg,
    usize_arg,
};
use crate::error::{py, CoreError};
use crate::pipe::{CoreControl, CorePipe};
use pipe_core::model::assembly::Formulation;
use pipe_core::numerics::newmark::IntegratorKind;
use pipe_core::run::{run_many, Failure, Monitor, Outcome, CHECK_EVERY};
use pipe_core::spec::{self as core, Corrector, Cpu, FlowSpeed, Integrator, Limits, Record, Start};

/// How often the waiting thread looks at signals and reports progress.
const POLL: Duration = Duration::from_millis(50);

/// A validated simulation spec. Built by `pipeflow.Simulation`.
#[pyclass(module = "pipeflow._core", name = "Simulation", frozen)]
pub struct Simulation {
    pub inner: Arc<core::Simulation>,
    /// The constructor's arguments (for `__reduce__`).
    kwargs: Py<PyDict>,
}

/// The constructor of `Simulation` from one list of its keywords: each line is a keyword
/// (all are keyword-only and required: `pipeflow.Simulation` holds the defaults) with the
/// type it arrives as, and, after `=>`, the field of the core spec it makes (a keyword
/// without one is read by another field's conversion); `core` lists the fields that no
/// keyword gives. The macro writes the `#[pyo3(signature)]`, the parameters, the spec
/// and the arguments kept for `__reduce__` from that list; `methods` are the other
/// methods of the class (PyO3 takes one `#[pymethods]` block). A spec field missing here
/// does not compile; `_core.pyi` lists the keywords in this order (stubtest and
/// `tests/test_api.py` compare them with the compiled signature).
macro_rules! simulation_keywords {
    (
        keywords { $( $kw:ident : $ty:ty $(=> $field:ident : $conv:expr)? ),+ $(,)? }
        core { $( $core_field:ident : $core_conv:expr ),* $(,)? }
        methods { $($methods:tt)* }
    ) => {
        #[pymethods]
        impl Simulation {
            #[new]
            #[pyo3(signature = (*, $($kw),+))]
            #[allow(clippy::too_many_arguments)]
            fn new(py_: Python<'_>, $($kw: $ty),+) -> PyResult<Self> {
                let inner = core::Simulation {
                    $($( $field: $conv, )?)+
                    $( $core_field: $core_conv, )*
                };
                py(inner.validate())?;
                let kwargs = PyDict::new(py_);
                $( kwargs.set_item(stringify!($kw), $kw)?; )+
                Ok(Simulation {
                    inner: Arc::new(inner),
                    kwargs: kwargs.unbind(),
                })
            }
            $($methods)*
        }
    };
}

simulation_keywords! {
    keywords {
        pipe: PyRef<'_, CorePipe> => pipe: pipe.inner.clone(),
        flow_speed: &Bound<'_, PyAny> => flow_speed: flow_speed_arg(flow_speed)?,
        formulation: &Bound<'_, PyAny> => formulation: choice_arg::<Formulation>(formulation)?,
        dt: &Bound<'_, PyAny> => dt: f64_arg("dt", dt)?,
        n_steps: &Bound<'_, PyAny> => n_steps: usize_arg("n_steps", n_steps)?,
        integrator: &Bound<'_, PyAny> => integrator: py(Integrator::parse(
            &text_arg("integrator", integrator, &IntegratorKind::expected())?,
            f64_arg("beta", beta)?,
            f64_arg("gamma", gamma)?,
            f64_arg("rho_inf", rho_inf)?,
        ))?,
        beta: &Bound<'_, PyAny>,
        gamma: &Bound<'_, PyAny>,
        rho_inf: &Bound<'_, PyAny>,
        iterations: &Bound<'_, PyAny> => iterations: usize_arg("iterations", iterations)?,
        corrector: &Bound<'_, PyAny> => corrector: choice_arg::<Corrector>(corrector)?,
        control: Option<PyRef<'_, CoreControl>> => control: control.as_ref().map(|c| c.inner.clone()),
        initial_tip_displacement: &Bound<'_, PyAny>,
        initial_displacement: Option<Bound<'_, PyAny>>
            => start: start_arg(initial_tip_displacement, initial_displacement.as_ref())?,
        base_acceleration: Option<Bound<'_, PyAny>> => base_acceleration: match &base_acceleration {
            Some(b) => Some(f64_array_arg("base_acceleration", b)?),
            None => None,
        },
        record: &Bound<'_, PyAny> => record: py(Record::parse(
            &text_vec_arg("record", record, &format!("channel names among {:?}", Record::NAMES))?,
            usize_arg("every", every)?,
        ))?,
        every: &Bound<'_, PyAny>,
        max_record_bytes: &Bound<'_, PyAny> => limits: Limits {
            max_record_bytes: usize_arg("max_record_bytes", max_record_bytes)?,
        },
    }
    core {
        cpu: cpu_from_env()?,
    }
    methods {
        /// Number of steps N.
        #[getter]
        fn n_steps(&self) -> usize {
            self.inner.n_steps
        }
        /// Number of samples kept (t = 0 included).
        #[getter]
        fn n_samples(&self) -> usize {
            self.inner.record.n_samples(self.inner.n_steps)
        }
        /// Bytes the record allocates.
        #[getter]
        fn record_bytes(&self) -> f64 {
            self.inner.record_bytes()
        }
        fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyTuple>> {
            reduce_with(slf.as_any(), slf.get().kwargs.bind(slf.py()).clone())
        }
    }
}

/// The fields of `sim` that differ from `pipe_core::spec::Simulation::accurate` (the Rust
/// constructor of pipeflow's default scheme) on the same pipe, flow speed and step count:
/// `[]` for a `pipeflow.Simulation` with every default, which checks the two homes of the
/// same numbers against each other field by field.
#[pyfunction]
pub fn accurate_differences(sim: PyRef<'_, Simulation>) -> PyResult<Vec<&'static str>> {
    let s = &*sim.inner;
    let FlowSpeed::Constant(v) = s.flow_speed else {
        return Err(CoreError(pipe_core::Error::invalid(
            "flow_speed",
            "samples",
            "a constant flow speed (the accurate constructor takes one)",
        ))
        .into());
    };
    let a = core::Simulation::accurate(s.pipe.clone(), v, s.n_steps);
    // every field, by name: a field added to the spec does not compile here until it is compared
    let core::Simulation {
        pipe,
        flow_speed,
        formulation,
        dt,
        n_steps,
        integrator,
        iterations,
        corrector,
        control,
        start,
        base_acceleration,
        record,
        limits,
        cpu,
    } = s;
    let same = [
        ("pipe", *pipe == a.pipe),
        ("flow_speed", *flow_speed == a.flow_speed),
        ("formulation", *formulation == a.formulation),
        ("dt", *dt == a.dt),
        ("n_steps", *n_steps == a.n_steps),
        ("integrator", *integrator == a.integrator),
        ("iterations", *iterations == a.iterations),
        ("corrector", *corrector == a.corrector),
        ("control", *control == a.control),
        ("start", *start == a.start),
        (
            "base_acceleration",
            *base_acceleration == a.base_acceleration,
        ),
        ("record", *record == a.record),
        ("limits", *limits == a.limits),
        ("cpu", *cpu == a.cpu),
    ];
    Ok(same.iter().filter(|(_, ok)| !ok).map(|(n, _)| *n).collect())
}

/// A constant flow speed, or its samples (a float64 array).
fn flow_speed_arg(obj: &Bound<'_, PyAny>) -> PyResult<FlowSpeed> {
    Ok(if obj.is_instance_of::<numpy::PyArray1<f64>>() {
        FlowSpeed::Sampled(f64_array_arg("flow_speed", obj)?)
    } else {
        FlowSpeed::Constant(f64_arg("flow_speed", obj)?)
    })
}

/// The start: the given displacement, else the static shape of the given tip w.
fn start_arg(
    initial_tip_displacement: &Bound<'_, PyAny>,
    initial_displacement: Option<&Bound<'_, PyAny>>,
) -> PyResult<Start> {
    Ok(match initial_displacement {
        Some(d) => Start::Displacement(f64_array_arg("initial_displacement", d)?),
        None => Start::StaticTip(f64_arg(
            "initial_tip_displacement",
            initial_tip_displacement,
        )?),
    })
}

/// N = round(duration/dt), the one step-count rule (an error unless duration/dt is within
/// 1e-9·N of an integer).
#[pyfunction]
pub fn n_steps_for(duration: &Bound<'_, PyAny>, dt: &Bound<'_, PyAny>) -> PyResult<usize> {
    py(core::n_steps_for(
        f64_arg("duration", duration)?,
        f64_arg("dt", dt)?,
    ))
}

/// Runs every simulation (in parallel, without the GIL) and returns, in order, for each
/// either its result dict or a pair (exception, partial result dict or None).
/// `progress(steps_done)` is called about every 50 ms; Ctrl-C cancels every run and
/// raises KeyboardInterrupt.
#[pyfunction]
#[pyo3(signature = (simulations, progress))]
pub fn run_simulations<'py>(
    py_: Python<'py>,
    simulations: Vec<PyRef<'py, Simulation>>,
    progress: Option<Bound<'py, PyAny>>,
) -> PyResult<Vec<Bound<'py, PyAny>>> {
    let sims: Vec<Arc<core::Simulation>> = simulations.iter().map(|s| s.inner.clone()).collect();
    let monitor = Monitor::new();
    let mut interrupt: Option<PyErr> = None;
    let results = std::thread::scope(|scope| {
        let (tx, rx) = mpsc::channel();
        let rx = std::sync::Mutex::new(rx);
        let (sims, monitor) = (&sims, &monitor);
        scope.spawn(move || {
            let _ = tx.send(run_many(sims, monitor));
        });
        loop {
            let got = py_.detach(|| match rx.lock() {
                Ok(r) => r.recv_timeout(POLL),
                Err(_) => Err(mpsc::RecvTimeoutError::Disconnected),
            });
            match got {
                Ok(out) => break out,
                Err(mpsc::RecvTimeoutError::Timeout) => {
                    if interrupt.is_none() {
                        if let Err(e) = py_.check_signals() {
                            monitor.cancel();
                            interrupt = Some(e);
                        } else if let Some(cb) = &progress {
                            if let Err(e) = cb.call1((monitor.steps_done(),)) {
                                monitor.cancel();
                                interrupt = Some(e);
                            }
                        }
                    }
                }
                Err(mpsc::RecvTimeoutError::Disconnected) => {
                    break Vec::new();
                }
            }
        }
    });
    if let Some(e) = interrupt {
        return Err(e);
    }
    if results.len() != sims.len() {
        return py(Err(pipe_core::Error::NotConverged {
            what: "run_simulations",
            detail: "a worker thread stopped without a result".into(),
        }));
    }
    if let Some(cb) = &progress {
        cb.call1((monitor.steps_done(),))?;
    }
    let mut out = Vec::with_capacity(results.len());
    for r in results {
        out.push(outcome_object(py_, r)?);
    }
    Ok(out)
}

/// The CPU code path from the environment variable `PIPEFLOW_CPU` (unset, empty or
/// "auto": AVX2 where the CPU has it; "baseline": baseline x86-64, for valgrind): read
/// here, at the boundary, once per spec; any other value is an `InvalidParameterError`
/// naming the variable.
fn cpu_from_env() -> PyResult<Cpu> {
    let value = std::env::var("PIPEFLOW_CPU").unwrap_or_default();
    py(Cpu::parse("PIPEFLOW_CPU", &value))
}

/// The base-acceleration record of a spec, if any (for the stepper).
pub fn base_record(sim: &core::Simulation) -> Option<&[f64]> {
    sim.base_acceleration.as_deref()
}

/// Runs one simulation whose moments come from a Python callable `law(t, y)` (called once
/// per step with the time t_k [s] and the measurement ỹ_k, returning r moments [N·m]);
/// returns its result dict or (exception, partial result dict or None), as
/// `run_simulations`. An exception raised by `law` ends the run and is raised.
#[pyfunction]
pub fn run_external<'py>(
    py_: Python<'py>,
    simulation: PyRef<'py, Simulation>,
    law: Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyAny>> {
    let sim = simulation.inner.clone();
    let mut raised: Option<PyErr> = None;
    let mut k = 0usize;
    let mut command = |t: f64, y: &[f64], u: &mut [f64]| -> pipe_core::Result<()> {
        k += 1;
        let call = || -> PyResult<Vec<f64>> {
            if k % CHECK_EVERY == 0 {
                py_.check_signals()?;
            }
            let out = law.call1((t, numpy::PyArray1::from_slice(py_, y)))?;
            law_moments(&law, &out, u.len(), t)
        };
        match call() {
            Ok(f) => {
                u.copy_from_slice(&f);
                Ok(())
            }
            Err(e) => {
                raised = Some(e);
                Err(pipe_core::Error::Interrupted {
                    step: k - 1,
                    time: t,
                })
            }
        }
    };
    let res = sim.run_commanded(&Monitor::new(), Some(&mut command));
    if let Some(e) = raised {
        return Err(e);
    }
    outcome_object(py_, res)
}

/// The moments a Python controller `law` returned (`out`, at time `t`) for `r`
/// actuators: r finite real numbers, or an `InvalidParameterError` naming the law and
/// showing its return value (not an argument the user never passed).
pub fn law_moments(
    law: &Bound<'_, PyAny>,
    out: &Bound<'_, PyAny>,
    r: usize,
    t: f64,
) -> PyResult<Vec<f64>> {
    let f = crate::conversion::f64_vec_arg("law", out).ok();
    match f {
        Some(f) if f.len() == r && f.iter().all(|x| x.is_finite()) => Ok(f),
        _ => py(Err(pipe_core::Error::invalid(
            "law",
            format!(
                "{} (the control law's return value at t = {t} s: {})",
                crate::conversion::shown(law),
                crate::conversion::shown(out)
            ),
            format!(
                "a callable (t, y) that returns {r} finite moment{} [N·m], one per actuator",
                if r == 1 { "" } else { "s" }
            ),
        ))),
    }
}

/// A run's result as Python sees it: the outcome dict, or (exception, partial outcome dict
/// or None) for a run that failed.
fn outcome_object<'py>(
    py_: Python<'py>,
    r: std::result::Result<Outcome, Failure>,
) -> PyResult<Bound<'py, PyAny>> {
    match r {
        Ok(o) => Ok(outcome_dict(py_, o)?.into_any()),
        Err(f) => {
            let exc = PyErr::from(CoreError(f.error))
                .into_value(py_)
                .into_bound(py_)
                .into_any();
            let partial = match f.partial {
                Some(o) => outcome_dict(py_, *o)?.into_any(),
                None => py_.None().into_bound(py_),
            };
            Ok(PyTuple::new(py_, [exc, partial])?.into_any())
        }
    }
}
