//! `CorePipe` and `CoreControl`: validated inputs built by `pipeflow.Pipe` and
//! `pipeflow.Control` (the Python dataclasses hold the defaults and the docs).

use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::conversion::{
    choice_arg, f64_arg, f64_vec_arg, opt_f64_arg, reduce_with, text_vec_arg, usize_arg,
};
use crate::error::py;
use pipe_core::control::sensors::{Feedback, Gain, Output, Sensing};
use pipe_core::control::{ControlLaw, Weighting};
use pipe_core::model::params::{EndLoadKind, Orientation, Spring};
use pipe_core::spec::Control;
use pipe_core::{Inertia, Pipe};

/// Validated pipe properties (SI). Built by `pipeflow.Pipe`.
#[pyclass(module = "pipeflow._core", name = "CorePipe", frozen)]
#[derive(Clone)]
pub struct CorePipe {
    pub inner: Pipe,
}

#[pymethods]
impl CorePipe {
    #[new]
    #[pyo3(signature = (*, youngs_modulus, length, outer_diameter, wall_thickness, pipe_density, fluid_density, n_elements, inertia, orientation, gravity, internal_damping, external_damping, tip_mass, tip_rotary_inertia, springs, end_load, end_load_kind))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        youngs_modulus: &Bound<'_, PyAny>,
        length: &Bound<'_, PyAny>,
        outer_diameter: &Bound<'_, PyAny>,
        wall_thickness: &Bound<'_, PyAny>,
        pipe_density: &Bound<'_, PyAny>,
        fluid_density: &Bound<'_, PyAny>,
        n_elements: &Bound<'_, PyAny>,
        inertia: &Bound<'_, PyAny>,
        orientation: &Bound<'_, PyAny>,
        gravity: &Bound<'_, PyAny>,
        internal_damping: &Bound<'_, PyAny>,
        external_damping: &Bound<'_, PyAny>,
        tip_mass: &Bound<'_, PyAny>,
        tip_rotary_inertia: &Bound<'_, PyAny>,
        springs: &Bound<'_, PyAny>,
        end_load: &Bound<'_, PyAny>,
        end_load_kind: &Bound<'_, PyAny>,
    ) -> PyResult<Self> {
        let n = usize_arg("n_elements", n_elements).map_err(|_| {
            py::<()>(Err(pipe_core::Error::invalid(
                "n_elements",
                n_elements.repr().map(|r| r.to_string()).unwrap_or_default(),
                format!(
                    "an integer in [1, {}]",
                    pipe_core::model::params::MAX_ELEMENTS
                ),
            )))
            .unwrap_err()
        })?;
        let inner = Pipe {
            youngs_modulus: f64_arg("youngs_modulus", youngs_modulus)?,
            length: f64_arg("length", length)?,
            outer_diameter: f64_arg("outer_diameter", outer_diameter)?,
            wall_thickness: f64_arg("wall_thickness", wall_thickness)?,
            pipe_density: f64_arg("pipe_density", pipe_density)?,
            fluid_density: f64_arg("fluid_density", fluid_density)?,
            n_elements: n,
            inertia: choice_arg::<Inertia>(inertia)?,
            orientation: choice_arg::<Orientation>(orientation)?,
            gravity: f64_arg("gravity", gravity)?,
            internal_damping: f64_arg("internal_damping", internal_damping)?,
            external_damping: f64_arg("external_damping", external_damping)?,
            tip_mass: f64_arg("tip_mass", tip_mass)?,
            tip_rotary_inertia: f64_arg("tip_rotary_inertia", tip_rotary_inertia)?,
            springs: springs_arg(springs)?,
            end_load: f64_arg("end_load", end_load)?,
            end_load_kind: choice_arg::<EndLoadKind>(end_load_kind)?,
        };
        py(inner.validate())?;
        Ok(CorePipe { inner })
    }
    /// The validated fields, as floats and ints (the Python dataclass stores these).
    fn fields<'py>(&self, py_: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        pipe_fields(py_, &self.inner)
    }
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, pyo3::types::PyTuple>> {
        reduce_with(slf.as_any(), pipe_fields(slf.py(), &slf.get().inner)?)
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
    fn gamma(&self) -> f64 {
        self.inner.gamma()
    }
    #[getter]
    fn alpha(&self) -> f64 {
        self.inner.alpha()
    }
    #[getter]
    fn end_load_parameter(&self) -> f64 {
        self.inner.end_load_parameter()
    }
    #[getter]
    fn n_dof(&self) -> usize {
        self.inner.n_dof()
    }
}

fn pipe_fields<'py>(py_: Python<'py>, p: &Pipe) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py_);
    d.set_item("youngs_modulus", p.youngs_modulus)?;
    d.set_item("length", p.length)?;
    d.set_item("outer_diameter", p.outer_diameter)?;
    d.set_item("wall_thickness", p.wall_thickness)?;
    d.set_item("pipe_density", p.pipe_density)?;
    d.set_item("fluid_density", p.fluid_density)?;
    d.set_item("n_elements", p.n_elements)?;
    d.set_item("inertia", p.inertia.name())?;
    d.set_item("orientation", p.orientation.name())?;
    d.set_item("gravity", p.gravity)?;
    d.set_item("internal_damping", p.internal_damping)?;
    d.set_item("external_damping", p.external_damping)?;
    d.set_item("tip_mass", p.tip_mass)?;
    d.set_item("tip_rotary_inertia", p.tip_rotary_inertia)?;
    let springs: Vec<(f64, f64, f64)> = p
        .springs
        .iter()
        .map(|s| (s.x_over_l, s.k_w, s.k_theta))
        .collect();
    d.set_item("springs", pyo3::types::PyTuple::new(py_, springs)?)?;
    d.set_item("end_load", p.end_load)?;
    d.set_item("end_load_kind", p.end_load_kind.name())?;
    Ok(d)
}

/// `springs`: a sequence of (x/L, k_w, k_θ) triples of real numbers.
fn springs_arg(obj: &Bound<'_, PyAny>) -> PyResult<Vec<Spring>> {
    let bad = || {
        crate::conversion::type_error(
            "springs",
            obj,
            "a sequence of (x_over_L, k_w, k_theta) triples of real numbers",
        )
    };
    if obj.is_instance_of::<pyo3::types::PyString>() {
        return Err(bad());
    }
    let mut out = Vec::new();
    for item in obj.try_iter().map_err(|_| bad())? {
        let v = f64_vec_arg("springs", &item?).map_err(|_| bad())?;
        let [x_over_l, k_w, k_theta] = v[..] else {
            return Err(bad());
        };
        out.push(Spring {
            x_over_l,
            k_w,
            k_theta,
        });
    }
    Ok(out)
}

/// The data of Lin & Tsai (1997) §4 (the one place they are written: `Pipe::lin_tsai_1997`).
#[pyfunction]
pub fn lin_tsai_1997(py_: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    pipe_fields(py_, &Pipe::lin_tsai_1997())
}

/// Validated control set-up (mesh-independent checks; the mesh is checked with the run).
/// Built by `pipeflow.Control`.
#[pyclass(module = "pipeflow._core", name = "CoreControl", frozen)]
#[derive(Clone)]
pub struct CoreControl {
    pub inner: Control,
}

#[pymethods]
impl CoreControl {
    #[new]
    #[pyo3(signature = (*, actuators, q_over_w, w, t_on, max_moment, law, weighting, gain, sensors, noise,
        delay, seed, lag, estimator))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        actuators: &Bound<'_, PyAny>,
        q_over_w: &Bound<'_, PyAny>,
        w: &Bound<'_, PyAny>,
        t_on: &Bound<'_, PyAny>,
        max_moment: &Bound<'_, PyAny>,
        law: &Bound<'_, PyAny>,
        weighting: &Bound<'_, PyAny>,
        gain: Option<Bound<'_, PyAny>>,
        sensors: &Bound<'_, PyAny>,
        noise: &Bound<'_, PyAny>,
        delay: &Bound<'_, PyAny>,
        seed: &Bound<'_, PyAny>,
        lag: &Bound<'_, PyAny>,
        estimator: Option<Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let gain = matrix_arg("gain", gain.as_ref(), "(r, m)")?;
        let sensors = text_vec_arg(
            "sensors",
            sensors,
            &format!("{} or \"state\"", Output::FORMS),
        )?;
        let estimator = matrix_arg("estimator", estimator.as_ref(), "(n_z, m)")?;
        let sensing = if sensors.len() == 1 && sensors[0] == "state" {
            Sensing::State
        } else {
            Sensing::Outputs(
                sensors
                    .iter()
                    .map(|s| py(Output::parse(s)))
                    .collect::<PyResult<Vec<_>>>()?,
            )
        };
        let feedback = Feedback {
            gain,
            estimator,
            sensing,
            noise: f64_vec_arg("noise", noise)?,
            delay: usize_arg("delay", delay)?,
            seed: usize_arg("seed", seed)? as u64,
        };
        let inner = Control {
            actuators: f64_vec_arg("actuators", actuators)?,
            q_over_w: f64_arg("q_over_w", q_over_w)?,
            w: f64_arg("w", w)?,
            t_on: f64_arg("t_on", t_on)?,
            max_moment: opt_f64_arg("max_moment", max_moment)?,
            law: choice_arg::<ControlLaw>(law)?,
            weighting: choice_arg::<Weighting>(weighting)?,
            feedback,
            lag: opt_f64_arg("lag", lag)?,
        };
        py(inner.check())?;
        Ok(CoreControl { inner })
    }
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, pyo3::types::PyTuple>> {
        reduce_with(slf.as_any(), slf.get().fields(slf.py())?)
    }
    /// The validated fields (actuators as a tuple of x/L).
    fn fields<'py>(&self, py_: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let c = &self.inner;
        let d = PyDict::new(py_);
        d.set_item("actuators", pyo3::types::PyTuple::new(py_, &c.actuators)?)?;
        d.set_item("q_over_w", c.q_over_w)?;
        d.set_item("w", c.w)?;
        d.set_item("t_on", c.t_on)?;
        d.set_item("max_moment", c.max_moment)?;
        d.set_item("law", c.law.name())?;
        d.set_item("weighting", c.weighting.name())?;
        let fb = &c.feedback;
        for (name, g) in [("gain", &fb.gain), ("estimator", &fb.estimator)] {
            match g {
                Some(g) => d.set_item(
                    name,
                    crate::conversion::mat(py_, g.values.clone(), g.rows, g.cols)?,
                )?,
                None => d.set_item(name, py_.None())?,
            }
        }
        let sensors: Vec<String> = match &fb.sensing {
            Sensing::State => vec!["state".into()],
            Sensing::Outputs(o) => o.iter().map(|x| x.name()).collect(),
        };
        d.set_item("sensors", pyo3::types::PyTuple::new(py_, sensors)?)?;
        d.set_item("noise", pyo3::types::PyTuple::new(py_, &fb.noise)?)?;
        d.set_item("delay", fb.delay)?;
        d.set_item("seed", fb.seed)?;
        d.set_item("lag", c.lag)?;
        Ok(d)
    }
}

/// An optional two-dimensional float64 array as a [`Gain`].
fn matrix_arg(
    name: &'static str,
    obj: Option<&Bound<'_, PyAny>>,
    shape: &str,
) -> PyResult<Option<Gain>> {
    let Some(g) = obj else { return Ok(None) };
    let a: numpy::PyReadonlyArray2<'_, f64> = g.extract().map_err(|_| {
        py::<()>(Err(pipe_core::Error::invalid(
            name,
            g.repr().map(|r| r.to_string()).unwrap_or_default(),
            format!("a two-dimensional float64 array {shape}"),
        )))
        .unwrap_err()
    })?;
    let arr = a.as_array();
    let s = arr.shape().to_vec();
    Ok(Some(Gain {
        rows: s[0],
        cols: s[1],
        values: arr.iter().copied().collect(),
    }))
}
