//! The linear model (Appendix (A5)–(A6)): global matrices, eigenvalues and modes,
//! stability boundaries, the static start, and the linearised closed loop (§3, (21)).

use numpy::{Complex64, IntoPyArray, PyArray1, PyArrayMethods};
use pyo3::prelude::*;

use crate::conversion::{
    choice_arg, complex_array, f64_arg, f64_array_arg, f64_vec_arg, faer_to_numpy, text_arg,
    text_vec_arg, type_error, usize_arg,
};
use crate::error::{self, py};
use crate::pipe::{CoreControl, CorePipe};
use pipe_core::linear;
use pipe_core::model::params::Section;
use pipe_core::numerics::newmark::IntegratorKind;
use pipe_core::spec::Integrator;
use pipe_core::Monitor;
use pipe_core::{Formulation, Model};

fn section(p: &CorePipe, v: f64) -> PyResult<Section> {
    py(p.inner.check_flow_speed(v))?;
    Ok(p.inner.section(v))
}

/// Global (M, C, K) at `flow_speed` (free DOFs, (u, w, θ) per node), of the straight pipe
/// or at the geometry of `displacement` (n_dof,).
#[pyfunction]
#[pyo3(signature = (pipe, flow_speed, formulation, displacement))]
pub fn global_matrices<'py>(
    py_: Python<'py>,
    pipe: &CorePipe,
    flow_speed: &Bound<'py, PyAny>,
    formulation: &Bound<'py, PyAny>,
    displacement: Option<Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyAny>> {
    let m = Model::new(
        section(pipe, f64_arg("flow_speed", flow_speed)?)?,
        choice_arg::<Formulation>(formulation)?,
    );
    py(pipe_core::model::assembly::GLOBAL_MATRICES.check(m.n_elements()))?;
    let d = match &displacement {
        Some(d) => Some(f64_array_arg("displacement", d)?),
        None => None,
    };
    let (mm, cc, kk) = error::no_panic("the global matrices", || match &d {
        Some(d) => py(m.matrices_at(d)),
        None => Ok(m.linear_matrices()),
    })?;
    Ok((
        faer_to_numpy(py_, &mm)?,
        faer_to_numpy(py_, &cc)?,
        faer_to_numpy(py_, &kk)?,
    )
        .into_pyobject(py_)?
        .into_any())
}

/// Refuses, before anything is allocated, a mesh too large for the dense `analysis`
/// ("global_matrices", "state_space", "state_space_all", "discrete_plant"): the one
/// dense-size guard of the core (`pipe_core::dense`) for the paths that Python assembles.
#[pyfunction]
pub fn dense_guard(pipe: &CorePipe, analysis: &str) -> PyResult<()> {
    use pipe_core::control::design;
    let kind = match analysis {
        "global_matrices" => pipe_core::model::assembly::GLOBAL_MATRICES,
        "state_space" => design::STATE_SPACE,
        "state_space_all" => design::STATE_SPACE_ALL_DOFS,
        "discrete_plant" => design::CLOSED_LOOP_MAP,
        _ => return py(Err(pipe_core::Error::invalid(
            "analysis",
            format!("{analysis:?}"),
            "one of \"global_matrices\", \"state_space\", \"state_space_all\", \"discrete_plant\"",
        ))),
    };
    py(kind.check(pipe.inner.n_elements))
}

/// Eigenvalues λ (Im ≥ 0, by frequency), displacement mode shapes (m, n_dof), axial flags.
#[pyfunction]
pub fn modes<'py>(
    py_: Python<'py>,
    pipe: &CorePipe,
    flow_speed: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyAny>> {
    let s = section(pipe, f64_arg("flow_speed", flow_speed)?)?;
    let md = interruptible_detached(py_, move || linear::modes(&s))?.map_err(error::CoreError)?;
    let n = pipe.inner.n_dof();
    let lam: Vec<Complex64> = md
        .lambda
        .iter()
        .map(|z| Complex64::new(z.re, z.im))
        .collect();
    let mut sh = Vec::with_capacity(md.shapes.len() * n);
    for v in &md.shapes {
        sh.extend(v.iter().map(|z| Complex64::new(z.re, z.im)));
    }
    let m = lam.len();
    let shapes = PyArray1::from_vec(py_, sh).reshape([m, n])?;
    Ok(
        (lam.into_pyarray(py_), shapes, md.is_axial.into_pyarray(py_))
            .into_pyobject(py_)?
            .into_any(),
    )
}

/// Eigenvalues λ (Im ≥ 0, by frequency) and axial flags, without mode shapes: all of
/// them (dense), or with `n_modes` the bending eigenvalues nearest the origin (the
/// slowest, by shift-invert Arnoldi on the band pencil, O(n); every flag false).
#[pyfunction]
#[pyo3(signature = (pipe, flow_speed, n_modes=None))]
pub fn eigenvalues<'py>(
    py_: Python<'py>,
    pipe: &CorePipe,
    flow_speed: &Bound<'py, PyAny>,
    n_modes: Option<i64>,
) -> PyResult<Bound<'py, PyAny>> {
    let s = section(pipe, f64_arg("flow_speed", flow_speed)?)?;
    let (lam, axial) = match n_modes {
        None => py(interruptible_detached(py_, move || {
            linear::eigenvalues(&s)
        })?)?,
        Some(k) => {
            let k = usize::try_from(k).map_err(|_| {
                error::CoreError(pipe_core::Error::invalid(
                    "n_modes",
                    k,
                    format!(
                        "an integer in [1, {}] (or None: every eigenvalue)",
                        (2 * s.n_elements).min(linear::MAX_BAND_MODES)
                    ),
                ))
            })?;
            let lam = py(interruptible_detached(py_, move || {
                linear::slowest_bending_eigenvalues(&s, k)
            })?)?;
            let n = lam.len();
            (lam, vec![false; n])
        }
    };
    let lam: Vec<Complex64> = lam.iter().map(|z| Complex64::new(z.re, z.im)).collect();
    Ok((lam.into_pyarray(py_), axial.into_pyarray(py_))
        .into_pyobject(py_)?
        .into_any())
}

/// Runs a stability search on a worker thread while this thread (briefly holding the
/// GIL every 50 ms) watches for Ctrl-C, which stops the search at its next eigen-solve.
fn interruptible<T: Send>(py_: Python<'_>, work: impl FnOnce(&Monitor) -> T + Send) -> PyResult<T> {
    let monitor = Monitor::new();
    let mut signal: Option<PyErr> = None;
    let out = std::thread::scope(|scope| {
        let m = &monitor;
        let h = scope.spawn(move || work(m));
        let mut wait = std::time::Duration::from_micros(250);
        while !h.is_finished() {
            py_.detach(|| std::thread::sleep(wait));
            wait = (wait * 2).min(std::time::Duration::from_millis(20));
            if signal.is_none() {
                if let Err(e) = py_.check_signals() {
                    monitor.cancel();
                    signal = Some(e);
                }
            }
        }
        h.join()
    });
    if let Some(e) = signal {
        return Err(e);
    }
    out.map_err(|_| {
        pyo3::exceptions::PyRuntimeError::new_err("the stability search stopped unexpectedly")
    })
}

/// Runs one long, indivisible computation (a dense eigen-solve, the closed-loop map) on
/// a detached worker thread while this thread watches for Ctrl-C every ≤ 20 ms. On a
/// signal it returns at once with the `KeyboardInterrupt`; the worker cannot be stopped
/// inside a factorisation, so it finishes in the background and its result is dropped.
fn interruptible_detached<T: Send + 'static>(
    py_: Python<'_>,
    work: impl FnOnce() -> T + Send + 'static,
) -> PyResult<T> {
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::Builder::new()
        .name("pipeflow-linear".into())
        .spawn(move || {
            // a panic (an allocation the system refuses inside faer) is sent as an error
            let out = std::panic::catch_unwind(std::panic::AssertUnwindSafe(work));
            let _ = tx.send(out);
        })
        .map_err(|e| {
            pyo3::exceptions::PyRuntimeError::new_err(format!("could not start a worker: {e}"))
        })?;
    let rx = std::sync::Mutex::new(rx); // shared with the GIL-free wait below
    let mut wait = std::time::Duration::from_micros(250);
    loop {
        let got = py_.detach(|| match rx.lock() {
            Ok(r) => r.recv_timeout(wait),
            Err(_) => Err(std::sync::mpsc::RecvTimeoutError::Disconnected),
        });
        match got {
            Ok(Ok(out)) => return Ok(out),
            Ok(Err(panic)) => return Err(error::from_panic("the linear analysis", panic)),
            Err(std::sync::mpsc::RecvTimeoutError::Timeout) => {}
            Err(std::sync::mpsc::RecvTimeoutError::Disconnected) => {
                return Err(pyo3::exceptions::PyRuntimeError::new_err(
                    "the linear analysis stopped unexpectedly",
                ))
            }
        }
        wait = (wait * 2).min(std::time::Duration::from_millis(20));
        py_.check_signals()?;
    }
}

/// The integrator by name with its parameters (β, γ for Newmark; ρ∞ for generalized-α).
fn integrator_arg(
    name: &Bound<'_, PyAny>,
    beta: &Bound<'_, PyAny>,
    gamma: &Bound<'_, PyAny>,
    rho_inf: &Bound<'_, PyAny>,
) -> PyResult<Integrator> {
    py(Integrator::parse(
        &text_arg("integrator", name, &IntegratorKind::expected())?,
        f64_arg("beta", beta)?,
        f64_arg("gamma", gamma)?,
        f64_arg("rho_inf", rho_inf)?,
    ))
}

/// The `method` argument, "auto" when it is not given.
fn method_or_auto<'py>(py_: Python<'py>, method: Option<Bound<'py, PyAny>>) -> Bound<'py, PyAny> {
    method.unwrap_or_else(|| pyo3::types::PyString::new(py_, "auto").into_any())
}

fn boundary_tuple(b: linear::Boundary) -> (f64, bool, f64) {
    (b.speed, b.lost, b.omega)
}

/// The search options: `resolution` a real number, `n_scan` None or an integer (one
/// that is negative or beyond 64 bits is refused with its own value; the core checks
/// the range), `method` one of `pipe_core::linear::Method`'s names.
fn search(
    resolution: &Bound<'_, PyAny>,
    n_scan: Option<&Bound<'_, PyAny>>,
    method: &Bound<'_, PyAny>,
) -> PyResult<linear::Search> {
    let resolution = f64_arg("resolution", resolution)?;
    let method = choice_arg::<linear::Method>(method)?;
    let n_scan = match n_scan {
        Some(n) if !n.is_none() => Some(usize_arg("n_scan", n).map_err(|_| {
            type_error(
                "n_scan",
                n,
                &format!("an integer in [2, {}] (or None)", linear::MAX_SCAN_STEPS),
            )
        })?),
        _ => None,
    };
    Ok(linear::Search {
        resolution,
        n_scan,
        method,
    })
}

/// (v [m/s], lost, ω [rad/s]) of the first loss of stability in (0, v_max], at the
/// resolution Δu = `resolution` (see `pipe_core::linear`).
#[pyfunction]
#[pyo3(signature = (pipe, v_max, resolution, method=None))]
pub fn critical_flow_speed<'py>(
    py_: Python<'py>,
    pipe: &CorePipe,
    v_max: &Bound<'py, PyAny>,
    resolution: &Bound<'py, PyAny>,
    method: Option<Bound<'py, PyAny>>,
) -> PyResult<(f64, bool, f64)> {
    let family = linear::SpeedFamily::pipe(&pipe.inner);
    let v_max = f64_arg("v_max", v_max)?;
    let opts = search(resolution, None, &method_or_auto(py_, method))?;
    let b = interruptible(py_, |monitor| {
        linear::critical_speed(&family, v_max, "v_max", "flow_speed", &opts, monitor)
    })?;
    py(b).map(boundary_tuple)
}

/// Every (v, lost, ω) where stability changes in (0, v_max].
#[pyfunction]
#[pyo3(signature = (pipe, v_max, resolution, n_scan, method=None))]
pub fn stability_boundaries<'py>(
    py_: Python<'py>,
    pipe: &CorePipe,
    v_max: &Bound<'py, PyAny>,
    resolution: &Bound<'py, PyAny>,
    n_scan: Option<Bound<'py, PyAny>>,
    method: Option<Bound<'py, PyAny>>,
) -> PyResult<Vec<(f64, bool, f64)>> {
    let family = linear::SpeedFamily::pipe(&pipe.inner);
    let v_max = f64_arg("v_max", v_max)?;
    let opts = search(resolution, n_scan.as_ref(), &method_or_auto(py_, method))?;
    let b = interruptible(py_, |monitor| {
        linear::stability_boundaries(&family, v_max, "v_max", &opts, monitor)
    })?;
    py(b).map(|v| v.into_iter().map(boundary_tuple).collect())
}

/// Dimensionless form (EI = L = μp + μf = 1): first loss of stability in u, (u, lost, ω).
#[pyfunction]
#[pyo3(signature = (beta, n_elements, u_max, resolution, method=None))]
pub fn dimensionless_critical_speed<'py>(
    py_: Python<'py>,
    beta: &Bound<'py, PyAny>,
    n_elements: &Bound<'py, PyAny>,
    u_max: &Bound<'py, PyAny>,
    resolution: &Bound<'py, PyAny>,
    method: Option<Bound<'py, PyAny>>,
) -> PyResult<(f64, bool, f64)> {
    let family = py(linear::SpeedFamily::dimensionless(
        f64_arg("beta", beta)?,
        usize_arg("n_elements", n_elements)?,
    ))?;
    let u_max = f64_arg("u_max", u_max)?;
    let opts = search(resolution, None, &method_or_auto(py_, method))?;
    let b = interruptible(py_, |monitor| {
        linear::critical_speed(&family, u_max, "u_max", "u", &opts, monitor)
    })?;
    py(b).map(boundary_tuple)
}

/// Dimensionless form: every (u, lost, ω) in (0, u_max].
#[pyfunction]
#[pyo3(signature = (beta, n_elements, u_max, resolution, n_scan, method=None))]
pub fn dimensionless_stability_boundaries<'py>(
    py_: Python<'py>,
    beta: &Bound<'py, PyAny>,
    n_elements: &Bound<'py, PyAny>,
    u_max: &Bound<'py, PyAny>,
    resolution: &Bound<'py, PyAny>,
    n_scan: Option<Bound<'py, PyAny>>,
    method: Option<Bound<'py, PyAny>>,
) -> PyResult<Vec<(f64, bool, f64)>> {
    let family = py(linear::SpeedFamily::dimensionless(
        f64_arg("beta", beta)?,
        usize_arg("n_elements", n_elements)?,
    ))?;
    let u_max = f64_arg("u_max", u_max)?;
    let opts = search(resolution, n_scan.as_ref(), &method_or_auto(py_, method))?;
    let b = interruptible(py_, |monitor| {
        linear::stability_boundaries(&family, u_max, "u_max", &opts, monitor)
    })?;
    py(b).map(|v| v.into_iter().map(boundary_tuple).collect())
}

/// Bending eigenvalues of the dimensionless form at u (Im ≥ 0).
#[pyfunction]
pub fn dimensionless_eigenvalues<'py>(
    py_: Python<'py>,
    u: &Bound<'py, PyAny>,
    beta: &Bound<'py, PyAny>,
    n_elements: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArray1<Complex64>>> {
    let s = py(Section::dimensionless(
        f64_arg("u", u)?,
        f64_arg("beta", beta)?,
        usize_arg("n_elements", n_elements)?,
    ))?;
    let lam = py(linear::bending_eigenvalues(&s))?;
    Ok(lam
        .iter()
        .map(|z| Complex64::new(z.re, z.im))
        .collect::<Vec<_>>()
        .into_pyarray(py_))
}

/// Static (u, w, θ) of nodes 1 … n under a transverse dead tip force [N] at v = 0.
#[pyfunction]
pub fn static_deflection<'py>(
    py_: Python<'py>,
    pipe: &CorePipe,
    tip_force: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let tip_force = crate::conversion::f64_arg("tip_force", tip_force)?;
    let p = pipe.inner.clone();
    let d = interruptible_detached(py_, move || {
        pipe_core::statics::static_deflection(&p, tip_force)
    })?;
    Ok(py(d)?.into_pyarray(py_))
}

/// (tip force [N], displacements) of the static shape with tip w = `tip_w` [m].
#[pyfunction]
pub fn deflection_with_tip_w<'py>(
    py_: Python<'py>,
    pipe: &CorePipe,
    tip_w: &Bound<'py, PyAny>,
) -> PyResult<(f64, Bound<'py, PyArray1<f64>>)> {
    let tip_w = crate::conversion::f64_arg("tip_w", tip_w)?;
    let p = pipe.inner.clone();
    let (f, d) = py(interruptible_detached(py_, move || {
        pipe_core::statics::deflection_with_tip_w(&p, tip_w)
    })?)?;
    Ok((f, d.into_pyarray(py_)))
}

/// What the closed-loop and reduced-model entry points share: the section at v, the
/// formulation, the integrator, and the control setting resolved for them (`None`: no
/// control).
struct DesignInputs {
    dt: f64,
    section: Section,
    formulation: Formulation,
    integrator: Integrator,
    control: Option<pipe_core::control::ControlSpec>,
}

#[allow(clippy::too_many_arguments)]
fn design_inputs(
    pipe: &CorePipe,
    flow_speed: &Bound<'_, PyAny>,
    dt: &Bound<'_, PyAny>,
    formulation: &Bound<'_, PyAny>,
    integrator: &Bound<'_, PyAny>,
    beta: &Bound<'_, PyAny>,
    gamma: &Bound<'_, PyAny>,
    rho_inf: &Bound<'_, PyAny>,
    control: Option<&PyRef<'_, CoreControl>>,
) -> PyResult<DesignInputs> {
    let flow_speed = f64_arg("flow_speed", flow_speed)?;
    let dt = f64_arg("dt", dt)?;
    let section = section(pipe, flow_speed)?;
    let formulation = choice_arg::<Formulation>(formulation)?;
    let integrator = integrator_arg(integrator, beta, gamma, rho_inf)?;
    let control = match control {
        Some(c) => Some(py(c.inner.resolve_for(
            &pipe.inner,
            flow_speed,
            formulation,
            integrator,
            dt,
        ))?),
        None => None,
    };
    Ok(DesignInputs {
        dt,
        section,
        formulation,
        integrator,
        control,
    })
}

fn closed_loop_tuple<'py>(
    py_: Python<'py>,
    cl: &pipe_core::control::design::ClosedLoop,
) -> ClosedLoop<'py> {
    (
        complex_array(py_, &cl.multipliers),
        cl.spectral_radius,
        complex_array(py_, &cl.continuous),
        cl.physical.clone().into_pyarray(py_),
    )
}

/// (multipliers, spectral radius, continuous-time eigenvalues, physical flags).
type ClosedLoop<'py> = (
    Bound<'py, PyArray1<Complex64>>,
    f64,
    Bound<'py, PyArray1<Complex64>>,
    Bound<'py, PyArray1<bool>>,
);

/// Multipliers (complex, by decreasing modulus) and spectral radius of the linearised
/// closed-loop step map about the straight state.
#[pyfunction]
#[pyo3(signature = (pipe, flow_speed, *, dt, formulation, integrator, beta, gamma, rho_inf, control))]
#[allow(clippy::too_many_arguments)]
pub fn closed_loop<'py>(
    py_: Python<'py>,
    pipe: &CorePipe,
    flow_speed: &Bound<'py, PyAny>,
    dt: &Bound<'py, PyAny>,
    formulation: &Bound<'py, PyAny>,
    integrator: &Bound<'py, PyAny>,
    beta: &Bound<'py, PyAny>,
    gamma: &Bound<'py, PyAny>,
    rho_inf: &Bound<'py, PyAny>,
    control: Option<PyRef<'py, CoreControl>>,
) -> PyResult<ClosedLoop<'py>> {
    let d = design_inputs(
        pipe,
        flow_speed,
        dt,
        formulation,
        integrator,
        beta,
        gamma,
        rho_inf,
        control.as_ref(),
    )?;
    let res = interruptible_detached(py_, move || {
        pipe_core::control::design::analyse(
            &d.section,
            d.formulation,
            d.dt,
            d.integrator,
            d.control.as_ref(),
        )
    })?;
    Ok(closed_loop_tuple(py_, &py(res)?))
}

/// (C_D (m, n_dof), names, units) of the outputs on the straight pipe: y = C_D D over the
/// free DOFs (u, w, θ of nodes 1 … n).
#[pyfunction]
pub fn output_matrix<'py>(
    py_: Python<'py>,
    pipe: &CorePipe,
    outputs: &Bound<'py, PyAny>,
) -> PyResult<(Bound<'py, PyAny>, Vec<String>, Vec<&'static str>)> {
    use pipe_core::control::sensors::{output_rows, Output};
    let outputs = text_vec_arg("outputs", outputs, Output::FORMS)?;
    let outs = outputs
        .iter()
        .map(|s| py(Output::parse(s)))
        .collect::<PyResult<Vec<_>>>()?;
    let model = Model::new(pipe.inner.section(0.0), Formulation::Paper);
    let c = py(output_rows(&model, &outs))?;
    let n = model.n_dof();
    Ok((
        crate::conversion::mat(py_, c, outs.len(), n)?,
        outs.iter().map(|o| o.name()).collect(),
        outs.iter().map(|o| o.unit()).collect(),
    ))
}

fn nodes_of(pipe: &CorePipe, actuators: &[f64]) -> PyResult<Vec<usize>> {
    use pipe_core::control::{ControlLaw, ControlSpec};
    let spec = py(ControlSpec::new(
        actuators,
        pipe.inner.n_elements,
        0.0,
        1.0,
        0.0,
        None,
        ControlLaw::Instantaneous,
    ))?;
    Ok(spec.nodes)
}

/// (Φ, Γ, Γ_g, carries_f) as NumPy arrays.
type Plant<'py> = (
    Bound<'py, PyAny>,
    Bound<'py, PyAny>,
    Bound<'py, PyAny>,
    bool,
);

/// The integrator's exact one-step map with explicit moments at `actuators` (x/L) and the
/// base input: (Φ, Γ, Γ_g, carries_f) over (D, Ḋ, D̈[, F, a_g]) of the bending DOFs.
#[pyfunction]
#[pyo3(signature = (pipe, flow_speed, *, dt, formulation, integrator, beta, gamma, rho_inf, actuators))]
#[allow(clippy::too_many_arguments)]
pub fn discrete_plant<'py>(
    py_: Python<'py>,
    pipe: &CorePipe,
    flow_speed: &Bound<'py, PyAny>,
    dt: &Bound<'py, PyAny>,
    formulation: &Bound<'py, PyAny>,
    integrator: &Bound<'py, PyAny>,
    beta: &Bound<'py, PyAny>,
    gamma: &Bound<'py, PyAny>,
    rho_inf: &Bound<'py, PyAny>,
    actuators: &Bound<'py, PyAny>,
) -> PyResult<Plant<'py>> {
    let flow_speed = f64_arg("flow_speed", flow_speed)?;
    let dt = f64_arg("dt", dt)?;
    let s = section(pipe, flow_speed)?;
    let form = choice_arg::<Formulation>(formulation)?;
    let integrator = integrator_arg(integrator, beta, gamma, rho_inf)?;
    py(integrator.coeffs(dt))?;
    let nodes = nodes_of(pipe, &f64_vec_arg("actuators", actuators)?)?;
    let p = error::no_panic("the discrete plant", || {
        py(py_.detach(|| {
            pipe_core::control::design::discrete_plant(&s, form, dt, integrator, &nodes)
        }))
    })?;
    Ok((
        faer_to_numpy(py_, &p.phi)?,
        faer_to_numpy(py_, &p.gamma)?,
        faer_to_numpy(py_, &p.gamma_g)?,
        p.carries_f,
    ))
}

/// The closed loop of law (21) with the base input: (Φ, Γ_g, carries_f) over the state of
/// `discrete_plant` (unscaled).
#[pyfunction]
#[pyo3(signature = (pipe, flow_speed, *, dt, formulation, integrator, beta, gamma, rho_inf, control))]
#[allow(clippy::too_many_arguments)]
pub fn closed_loop_base<'py>(
    py_: Python<'py>,
    pipe: &CorePipe,
    flow_speed: &Bound<'py, PyAny>,
    dt: &Bound<'py, PyAny>,
    formulation: &Bound<'py, PyAny>,
    integrator: &Bound<'py, PyAny>,
    beta: &Bound<'py, PyAny>,
    gamma: &Bound<'py, PyAny>,
    rho_inf: &Bound<'py, PyAny>,
    control: PyRef<'py, CoreControl>,
) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>, bool)> {
    let flow_speed = f64_arg("flow_speed", flow_speed)?;
    let dt = f64_arg("dt", dt)?;
    let s = section(pipe, flow_speed)?;
    let form = choice_arg::<Formulation>(formulation)?;
    let integrator = integrator_arg(integrator, beta, gamma, rho_inf)?;
    let spec = py(control
        .inner
        .resolve_for(&pipe.inner, flow_speed, form, integrator, dt))?;
    let p = error::no_panic("the closed loop", || {
        py(py_.detach(|| {
            pipe_core::control::design::closed_loop_with_base(&s, form, dt, integrator, &spec)
        }))
    })?;
    Ok((
        faer_to_numpy(py_, &p.phi)?,
        faer_to_numpy(py_, &p.gamma_g)?,
        p.carries_f,
    ))
}

/// H (n_dof, r): a unit moment at the rotation θ of the node at each actuator position
/// x/L (each on a mesh node, distinct), the actuator matrix of (12).
#[pyfunction]
pub fn actuator_matrix<'py>(
    py_: Python<'py>,
    pipe: &CorePipe,
    actuators: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyAny>> {
    let nodes = nodes_of(pipe, &f64_vec_arg("actuators", actuators)?)?;
    let (n, r) = (pipe.inner.n_dof(), nodes.len());
    let mut h = vec![0.0; n * r];
    for (i, k) in nodes.iter().enumerate() {
        h[(3 * k - 1) * r + i] = 1.0;
    }
    crate::conversion::mat(py_, h, n, r)
}

/// M r (n_dof,): the base-excitation load per unit a_g on the straight pipe (the load is
/// −M r a_g, r the rigid transverse translation of every node, root included).
#[pyfunction]
pub fn base_inertia<'py>(py_: Python<'py>, pipe: &CorePipe) -> Bound<'py, PyArray1<f64>> {
    let model = Model::new(pipe.inner.section(0.0), Formulation::Paper);
    pipe_core::control::design::base_inertia(&model).into_pyarray(py_)
}

/// (V, P, retained eigenvalues, Φ_r, Γ_r, Γ_g, carries_f) of the reduced model, and its
/// closed loop as [`closed_loop`] gives it.
type Reduced<'py> = (
    (
        Bound<'py, PyAny>,
        Bound<'py, PyAny>,
        Bound<'py, PyArray1<Complex64>>,
        Bound<'py, PyAny>,
        Bound<'py, PyAny>,
        Bound<'py, PyAny>,
        bool,
    ),
    ClosedLoop<'py>,
);

/// The reduced (modal) design model on the `n_modes` slowest modes with a static
/// correction ([`linear::reduced`]): with explicit moments at `actuators` (x/L, `control`
/// None) or the closed loop of law (21) of `control`.
#[pyfunction]
#[pyo3(signature = (pipe, flow_speed, *, dt, formulation, integrator, beta, gamma, rho_inf, n_modes, actuators, control))]
#[allow(clippy::too_many_arguments)]
pub fn reduced_model<'py>(
    py_: Python<'py>,
    pipe: &CorePipe,
    flow_speed: &Bound<'py, PyAny>,
    dt: &Bound<'py, PyAny>,
    formulation: &Bound<'py, PyAny>,
    integrator: &Bound<'py, PyAny>,
    beta: &Bound<'py, PyAny>,
    gamma: &Bound<'py, PyAny>,
    rho_inf: &Bound<'py, PyAny>,
    n_modes: &Bound<'py, PyAny>,
    actuators: &Bound<'py, PyAny>,
    control: Option<PyRef<'py, CoreControl>>,
) -> PyResult<Reduced<'py>> {
    let d = design_inputs(
        pipe,
        flow_speed,
        dt,
        formulation,
        integrator,
        beta,
        gamma,
        rho_inf,
        control.as_ref(),
    )?;
    let n_modes = usize_arg("n_modes", n_modes)?;
    py(d.integrator.coeffs(d.dt))?;
    let nodes = match &d.control {
        Some(sp) => sp.nodes.clone(),
        None => {
            // none: the open loop
            let acts = f64_vec_arg("actuators", actuators)?;
            if acts.is_empty() {
                vec![]
            } else {
                nodes_of(pipe, &acts)?
            }
        }
    };
    let res = interruptible_detached(py_, move || {
        let red = linear::reduced::reduced_model(
            &d.section,
            d.formulation,
            d.dt,
            d.integrator,
            n_modes,
            &nodes,
            d.control.as_ref(),
        )?;
        let cl = red.closed_loop()?;
        Ok::<_, pipe_core::Error>((red, cl))
    })?;
    let (red, cl) = py(res)?;
    Ok((
        (
            faer_to_numpy(py_, &red.basis)?,
            faer_to_numpy(py_, &red.projector)?,
            complex_array(py_, &red.eigenvalues),
            faer_to_numpy(py_, &red.phi)?,
            faer_to_numpy(py_, &red.gamma)?,
            faer_to_numpy(py_, &red.gamma_g)?,
            red.carries_f,
        ),
        closed_loop_tuple(py_, &cl),
    ))
}
