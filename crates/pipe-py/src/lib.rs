//! `pipeflow._core`: thin PyO3 bindings of `pipe-core` (no physics here).
//!
//! Arrays cross as flat slices; shapes are (time, …) with time first.

mod error;

use error::py;
use numpy::{Complex64, IntoPyArray, PyArray1, PyArrayMethods, PyReadonlyArray1};
use pipe_core::batch::{simulate_many, Case, Outcome};
use pipe_core::control::{ControlLaw, ControlSpec};
use pipe_core::linear;
use pipe_core::newmark::NewmarkParams;
use pipe_core::params::{check_flow_speed, Section};
use pipe_core::stepper::{run, Stepper as CoreStepper, StepperOptions, Trajectory};
use pipe_core::{Formulation, Inertia, Model, Pipe};
use pyo3::prelude::*;
use pyo3::types::PyDict;

fn mat<'py>(
    py: Python<'py>,
    data: Vec<f64>,
    rows: usize,
    cols: usize,
) -> PyResult<Bound<'py, PyAny>> {
    Ok(PyArray1::from_vec(py, data)
        .reshape([rows, cols])?
        .into_any())
}

fn faer_to_numpy<'py>(py: Python<'py>, m: &faer::Mat<f64>) -> PyResult<Bound<'py, PyAny>> {
    let (r, c) = (m.nrows(), m.ncols());
    let mut v = Vec::with_capacity(r * c);
    for i in 0..r {
        for j in 0..c {
            v.push(m[(i, j)]);
        }
    }
    mat(py, v, r, c)
}

/// Validated pipe properties (SI). Built by `pipeflow.Pipe`.
#[pyclass(module = "pipeflow._core", name = "CorePipe", frozen)]
#[derive(Clone)]
pub struct CorePipe {
    inner: Pipe,
}

#[pymethods]
impl CorePipe {
    #[new]
    #[pyo3(signature = (youngs_modulus, length, outer_diameter, wall_thickness, pipe_density, fluid_density, n_elements, inertia))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        youngs_modulus: f64,
        length: f64,
        outer_diameter: f64,
        wall_thickness: f64,
        pipe_density: f64,
        fluid_density: f64,
        n_elements: i64,
        inertia: &str,
    ) -> PyResult<Self> {
        if n_elements < 1 || n_elements > pipe_core::params::MAX_ELEMENTS as i64 {
            return py(Err(pipe_core::Error::invalid(
                "n_elements",
                n_elements,
                format!("an integer in [1, {}]", pipe_core::params::MAX_ELEMENTS),
            )));
        }
        let inner = Pipe {
            youngs_modulus,
            length,
            outer_diameter,
            wall_thickness,
            pipe_density,
            fluid_density,
            n_elements: n_elements as usize,
            inertia: py(Inertia::parse(inertia))?,
        };
        py(inner.validate())?;
        Ok(CorePipe { inner })
    }
    #[getter]
    fn bending_stiffness(&self) -> f64 {
        self.inner.ei()
    }
    #[getter]
    fn axial_stiffness(&self) -> f64 {
        self.inner.ea()
    }
    #[getter]
    fn second_moment(&self) -> f64 {
        self.inner.second_moment()
    }
    #[getter]
    fn area(&self) -> f64 {
        self.inner.area()
    }
    #[getter]
    fn pipe_mass_per_length(&self) -> f64 {
        self.inner.mu_p()
    }
    #[getter]
    fn fluid_mass_per_length(&self) -> f64 {
        self.inner.mu_f()
    }
    #[getter]
    fn mass_ratio(&self) -> f64 {
        self.inner.mass_ratio()
    }
    #[getter]
    fn n_dof(&self) -> usize {
        self.inner.n_dof()
    }
}

fn section(p: &CorePipe, v: f64) -> PyResult<Section> {
    py(check_flow_speed(v))?;
    Ok(p.inner.section(v))
}

/// Global (M, C, K) at `flow_speed` (free DOFs, (u, w, θ) per node), of the straight pipe
/// or at the geometry of `displacement` (n_dof,).
#[pyfunction]
#[pyo3(signature = (pipe, flow_speed, formulation = "paper", displacement = None))]
fn global_matrices<'py>(
    py_: Python<'py>,
    pipe: &CorePipe,
    flow_speed: f64,
    formulation: &str,
    displacement: Option<PyReadonlyArray1<'py, f64>>,
) -> PyResult<Bound<'py, PyAny>> {
    let m = Model::new(
        section(pipe, flow_speed)?,
        py(Formulation::parse(formulation))?,
    );
    let (mm, cc, kk) = match &displacement {
        Some(d) => py(m.matrices_at(d.as_slice()?))?,
        None => m.linear_matrices(),
    };
    Ok((
        faer_to_numpy(py_, &mm)?,
        faer_to_numpy(py_, &cc)?,
        faer_to_numpy(py_, &kk)?,
    )
        .into_pyobject(py_)?
        .into_any())
}

/// Eigenvalues λ (Im ≥ 0, by frequency), displacement mode shapes (m, n_dof), axial flags.
#[pyfunction]
fn modes<'py>(py_: Python<'py>, pipe: &CorePipe, flow_speed: f64) -> PyResult<Bound<'py, PyAny>> {
    let s = section(pipe, flow_speed)?;
    let md = py_.detach(|| linear::modes(&s)).map_err(error::CoreError)?;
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

/// Eigenvalues λ (Im ≥ 0, by frequency) and axial flags, without mode shapes.
#[pyfunction]
fn eigenvalues<'py>(
    py_: Python<'py>,
    pipe: &CorePipe,
    flow_speed: f64,
) -> PyResult<Bound<'py, PyAny>> {
    let s = section(pipe, flow_speed)?;
    let (lam, axial) = py(py_.detach(|| linear::eigenvalues(&s)))?;
    let lam: Vec<Complex64> = lam.iter().map(|z| Complex64::new(z.re, z.im)).collect();
    Ok((lam.into_pyarray(py_), axial.into_pyarray(py_))
        .into_pyobject(py_)?
        .into_any())
}

fn boundary_tuple(b: linear::Boundary) -> (f64, bool, f64) {
    (b.speed, b.lost, b.omega)
}

/// (v_cr [m/s], ω [rad/s]) of the first loss of stability in (0, v_max].
#[pyfunction]
fn critical_flow_speed(py_: Python<'_>, pipe: &CorePipe, v_max: f64) -> PyResult<(f64, bool, f64)> {
    let p = pipe.inner.clone();
    let b =
        py_.detach(|| linear::critical_speed(|v| Ok(p.section(v)), v_max, "v_max", "flow_speed"));
    py(b).map(boundary_tuple)
}

/// Every (v, lost, ω) where stability changes in (0, v_max].
#[pyfunction]
#[pyo3(signature = (pipe, v_max, n_scan = 400))]
fn stability_boundaries(
    py_: Python<'_>,
    pipe: &CorePipe,
    v_max: f64,
    n_scan: usize,
) -> PyResult<Vec<(f64, bool, f64)>> {
    let p = pipe.inner.clone();
    let b =
        py_.detach(|| linear::stability_boundaries(|v| Ok(p.section(v)), v_max, n_scan, "v_max"));
    py(b).map(|v| v.into_iter().map(boundary_tuple).collect())
}

/// Dimensionless form (EI = L = μp + μf = 1): first loss of stability in u, (u, lost, ω).
#[pyfunction]
fn dimensionless_critical_speed(
    py_: Python<'_>,
    beta: f64,
    n_elements: usize,
    u_max: f64,
) -> PyResult<(f64, bool, f64)> {
    let b = py_.detach(|| {
        linear::critical_speed(
            |u| Section::dimensionless(u, beta, n_elements),
            u_max,
            "u_max",
            "u",
        )
    });
    py(b).map(boundary_tuple)
}

/// Dimensionless form: every (u, lost, ω) in (0, u_max].
#[pyfunction]
#[pyo3(signature = (beta, n_elements, u_max, n_scan = 400))]
fn dimensionless_stability_boundaries(
    py_: Python<'_>,
    beta: f64,
    n_elements: usize,
    u_max: f64,
    n_scan: usize,
) -> PyResult<Vec<(f64, bool, f64)>> {
    let b = py_.detach(|| {
        linear::stability_boundaries(
            |u| Section::dimensionless(u, beta, n_elements),
            u_max,
            n_scan,
            "u_max",
        )
    });
    py(b).map(|v| v.into_iter().map(boundary_tuple).collect())
}

/// Bending eigenvalues of the dimensionless form at u (Im ≥ 0).
#[pyfunction]
fn dimensionless_eigenvalues<'py>(
    py_: Python<'py>,
    u: f64,
    beta: f64,
    n_elements: usize,
) -> PyResult<Bound<'py, PyArray1<Complex64>>> {
    let s = py(Section::dimensionless(u, beta, n_elements))?;
    let lam = py(linear::bending_eigenvalues(&s))?;
    Ok(lam
        .iter()
        .map(|z| Complex64::new(z.re, z.im))
        .collect::<Vec<_>>()
        .into_pyarray(py_))
}

/// Static (u, w, θ) of nodes 1 … n under a transverse dead tip force [N] at v = 0.
#[pyfunction]
fn static_deflection<'py>(
    py_: Python<'py>,
    pipe: &CorePipe,
    tip_force: f64,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let p = pipe.inner.clone();
    let d = py_.detach(|| pipe_core::statics::static_deflection(&p, tip_force));
    Ok(py(d)?.into_pyarray(py_))
}

/// (tip force [N], displacements) of the static shape with tip w = `tip_w` [m].
#[pyfunction]
fn deflection_with_tip_w<'py>(
    py_: Python<'py>,
    pipe: &CorePipe,
    tip_w: f64,
) -> PyResult<(f64, Bound<'py, PyArray1<f64>>)> {
    let p = pipe.inner.clone();
    let (f, d) = py(py_.detach(|| pipe_core::statics::deflection_with_tip_w(&p, tip_w)))?;
    Ok((f, d.into_pyarray(py_)))
}

#[allow(clippy::too_many_arguments)]
fn options(
    pipe: &Pipe,
    dt: f64,
    beta: f64,
    gamma: f64,
    iterations: i64,
    actuators: Option<Vec<f64>>,
    q_over_w: f64,
    w: f64,
    t_on: f64,
    max_moment: Option<f64>,
    law: &str,
) -> PyResult<StepperOptions> {
    if iterations < 0 {
        return py(Err(pipe_core::Error::invalid(
            "iterations",
            iterations,
            "an integer >= 0",
        )));
    }
    let control = match actuators {
        None => None,
        Some(a) => Some(py(ControlSpec::new(
            &a,
            pipe.n_elements,
            q_over_w,
            w,
            t_on,
            max_moment,
            py(ControlLaw::parse(law))?,
        ))?),
    };
    Ok(StepperOptions {
        dt,
        newmark: NewmarkParams { beta, gamma },
        iterations: iterations as usize,
        control,
    })
}

fn trajectory_dict<'py>(py_: Python<'py>, tr: Trajectory) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py_);
    let k = tr.len();
    d.set_item("t", tr.t.into_pyarray(py_))?;
    for (key, x) in [("d", tr.d), ("v", tr.v), ("a", tr.a)] {
        d.set_item(key, PyArray1::from_vec(py_, x).reshape([k, tr.n_nodes, 3])?)?;
    }
    d.set_item("f", mat(py_, tr.f, k, tr.r)?)?;
    d.set_item("cost", tr.cost.into_pyarray(py_))?;
    d.set_item("moment", mat(py_, tr.moment, k, tr.n_nodes)?)?;
    Ok(d)
}

fn stats_dict<'py>(py_: Python<'py>, s: pipe_core::stepper::Stats) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py_);
    d.set_item("steps", s.steps)?;
    d.set_item("solves", s.solves)?;
    d.set_item("iterations", s.iterations)?;
    d.set_item("unconverged", s.unconverged)?;
    d.set_item("saturated", s.saturated)?;
    Ok(d)
}

/// Step-by-step simulation (paper §2–3). See `pipeflow.Stepper`.
#[pyclass(module = "pipeflow._core", name = "Stepper")]
pub struct Stepper {
    inner: CoreStepper,
}

#[pymethods]
impl Stepper {
    #[new]
    #[pyo3(signature = (pipe, flow_speed, dt, initial_displacement, *, beta = 0.25, gamma = 0.5, formulation = "paper",
        iterations = 0, actuators = None, q_over_w = 1.0, w = 1.0, t_on = 0.0, max_moment = None, law = "instantaneous",
        base_acceleration = 0.0))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py_: Python<'_>,
        pipe: &CorePipe,
        flow_speed: f64,
        dt: f64,
        initial_displacement: PyReadonlyArray1<'_, f64>,
        beta: f64,
        gamma: f64,
        formulation: &str,
        iterations: i64,
        actuators: Option<Vec<f64>>,
        q_over_w: f64,
        w: f64,
        t_on: f64,
        max_moment: Option<f64>,
        law: &str,
        base_acceleration: f64,
    ) -> PyResult<Self> {
        let model = Model::new(
            section(pipe, flow_speed)?,
            py(Formulation::parse(formulation))?,
        );
        let opts = options(
            &pipe.inner,
            dt,
            beta,
            gamma,
            iterations,
            actuators,
            q_over_w,
            w,
            t_on,
            max_moment,
            law,
        )?;
        let d0 = initial_displacement.as_slice()?.to_vec();
        let inner = py(py_.detach(|| CoreStepper::new(model, opts, &d0, base_acceleration)))?;
        Ok(Stepper { inner })
    }
    /// Advance one step; `base_acceleration` is a_g at the end of the step [m/s²].
    #[pyo3(signature = (base_acceleration = 0.0))]
    fn step(&mut self, base_acceleration: f64) -> PyResult<()> {
        py(self.inner.step(base_acceleration))
    }
    /// Advance `n_steps` steps without the GIL; returns the samples after each step.
    #[pyo3(signature = (n_steps, base_acceleration = None))]
    fn run<'py>(
        &mut self,
        py_: Python<'py>,
        n_steps: usize,
        base_acceleration: Option<PyReadonlyArray1<'py, f64>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let acc = match &base_acceleration {
            Some(a) => Some(a.as_slice()?.to_vec()),
            None => None,
        };
        let inner = &mut self.inner;
        let mut tr = Trajectory::new(inner, n_steps);
        let res = py_.detach(|| run(inner, n_steps, acc.as_deref(), &mut tr));
        py(res)?;
        trajectory_dict(py_, tr)
    }
    /// The current sample as a one-row trajectory dict.
    fn sample<'py>(&self, py_: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let mut tr = Trajectory::new(&self.inner, 1);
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
        self.inner.control_force().to_vec().into_pyarray(py_)
    }
    #[getter]
    fn cost(&self) -> f64 {
        self.inner.cost()
    }
    #[getter]
    fn energy(&self) -> f64 {
        self.inner.energy()
    }
    #[getter]
    fn stats<'py>(&self, py_: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        stats_dict(py_, self.inner.stats())
    }
}

fn case_from_dict(pipe: &CorePipe, c: &Bound<'_, PyDict>) -> PyResult<Case> {
    let get_f = |k: &str, default: f64| -> PyResult<f64> {
        match c.get_item(k)? {
            Some(v) if !v.is_none() => v.extract(),
            _ => Ok(default),
        }
    };
    let get_s = |k: &str, default: &str| -> PyResult<String> {
        match c.get_item(k)? {
            Some(v) if !v.is_none() => v.extract(),
            _ => Ok(default.to_string()),
        }
    };
    let actuators: Option<Vec<f64>> = match c.get_item("actuators")? {
        Some(v) if !v.is_none() => Some(v.extract()?),
        _ => None,
    };
    let max_moment: Option<f64> = match c.get_item("max_moment")? {
        Some(v) if !v.is_none() => Some(v.extract()?),
        _ => None,
    };
    let n_steps: usize = c
        .get_item("n_steps")?
        .ok_or_else(|| pyo3::exceptions::PyKeyError::new_err("n_steps"))?
        .extract()?;
    let base: Option<Vec<f64>> = match c.get_item("base_acceleration")? {
        Some(v) if !v.is_none() => Some(v.extract::<PyReadonlyArray1<f64>>()?.as_slice()?.to_vec()),
        _ => None,
    };
    let iterations = get_f("iterations", 0.0)? as i64;
    let options = options(
        &pipe.inner,
        get_f("dt", 1e-3)?,
        get_f("beta", 0.25)?,
        get_f("gamma", 0.5)?,
        iterations,
        actuators,
        get_f("q_over_w", 1.0)?,
        get_f("w", 1.0)?,
        get_f("t_on", 0.0)?,
        max_moment,
        &get_s("law", "instantaneous")?,
    )?;
    Ok(Case {
        pipe: pipe.inner.clone(),
        flow_speed: get_f("flow_speed", f64::NAN)?,
        formulation: py(Formulation::parse(&get_s("formulation", "paper")?))?,
        options,
        initial_tip_displacement: get_f("initial_tip_displacement", 0.05)?,
        n_steps,
        base_acceleration: base,
    })
}

fn outcome_dict<'py>(py_: Python<'py>, o: Outcome) -> PyResult<Bound<'py, PyDict>> {
    let d = trajectory_dict(py_, o.trajectory)?;
    d.set_item("stats", stats_dict(py_, o.stats)?)?;
    d.set_item("initial_tip_force", o.initial_tip_force)?;
    Ok(d)
}

/// Runs whole cases (dicts of simulate inputs with `n_steps`) in parallel without the GIL.
/// Returns, in order, a result dict or the exception of each case (not raised).
#[pyfunction]
fn simulate_cases<'py>(
    py_: Python<'py>,
    pipe: &CorePipe,
    cases: Vec<Bound<'py, PyDict>>,
) -> PyResult<Vec<Bound<'py, PyAny>>> {
    let mut parsed = Vec::with_capacity(cases.len());
    let mut early: Vec<Option<PyErr>> = Vec::with_capacity(cases.len());
    for c in &cases {
        match case_from_dict(pipe, c) {
            Ok(case) => {
                parsed.push(Some(case));
                early.push(None);
            }
            Err(e) => {
                parsed.push(None);
                early.push(Some(e));
            }
        }
    }
    let runnable: Vec<Case> = parsed.iter().flatten().cloned().collect();
    let results = py_.detach(|| simulate_many(&runnable));
    let mut it = results.into_iter();
    let mut out = Vec::with_capacity(cases.len());
    for e in early {
        match e {
            Some(err) => out.push(err.into_value(py_).into_bound(py_).into_any()),
            None => match it.next().expect("one result per runnable case") {
                Ok(o) => out.push(outcome_dict(py_, o)?.into_any()),
                Err(err) => out.push(
                    PyErr::from(error::CoreError(err))
                        .into_value(py_)
                        .into_bound(py_)
                        .into_any(),
                ),
            },
        }
    }
    Ok(out)
}

/// Multipliers (complex, by decreasing modulus) and spectral radius of the linearised
/// closed-loop step map about the straight state.
#[pyfunction]
#[pyo3(signature = (pipe, flow_speed, dt, *, beta = 0.25, gamma = 0.5, formulation = "paper", actuators = None,
    q_over_w = 1.0, w = 1.0, law = "instantaneous"))]
#[allow(clippy::too_many_arguments)]
fn closed_loop<'py>(
    py_: Python<'py>,
    pipe: &CorePipe,
    flow_speed: f64,
    dt: f64,
    beta: f64,
    gamma: f64,
    formulation: &str,
    actuators: Option<Vec<f64>>,
    q_over_w: f64,
    w: f64,
    law: &str,
) -> PyResult<(Bound<'py, PyArray1<Complex64>>, f64)> {
    let s = section(pipe, flow_speed)?;
    let form = py(Formulation::parse(formulation))?;
    let opts = options(
        &pipe.inner,
        dt,
        beta,
        gamma,
        0,
        actuators,
        q_over_w,
        w,
        0.0,
        None,
        law,
    )?;
    let res = py_.detach(|| {
        pipe_core::closed_loop::analyse(&s, form, dt, opts.newmark, opts.control.as_ref())
    });
    let cl = py(res)?;
    let mu: Vec<Complex64> = cl
        .multipliers
        .iter()
        .map(|z| Complex64::new(z.re, z.im))
        .collect();
    Ok((mu.into_pyarray(py_), cl.spectral_radius))
}

#[pymodule]
mod _core {
    #[pymodule_export]
    use super::error::{DivergenceError, InvalidParameterError, NoInstabilityError, SolverError};
    #[pymodule_export]
    use super::{
        closed_loop, critical_flow_speed, deflection_with_tip_w, dimensionless_critical_speed,
        dimensionless_eigenvalues, dimensionless_stability_boundaries, eigenvalues,
        global_matrices, modes, simulate_cases, stability_boundaries, static_deflection, CorePipe,
        Stepper,
    };
    use pyo3::prelude::*;

    #[pymodule_init]
    fn init(m: &Bound<'_, PyModule>) -> PyResult<()> {
        m.add("__version__", env!("CARGO_PKG_VERSION"))
    }
}
