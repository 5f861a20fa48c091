//! Runs a fixed number of steps of the paper pipe at 22 m/s from a 1 mm start, for
//! instruction counting (`valgrind --tool=callgrind`), which is repeatable where
//! wall-clock benchmarks on a shared machine are noisy:
//! `cargo run --release -p pipe-core --example steps -- <n_elements> <n_steps>
//! [control] [run]` (`control`: the paper's law (21), actuator at x/L = 0.5, Q*/W = 6, nodal
//! weighting; `run`: the whole [`Simulation::run`], recording and diagnostics included;
//! `static`: from the non-linear static shape with a 0.05 m tip instead; `consistent`: the
//! consistent weighting of the control law; `accurate`: the default scheme of
//! `pipeflow.simulate`, the consistent formulation with generalized-α (ρ∞ = 0.9) and up to
//! four Newton passes; `unsteady`: a sampled flow speed 22 + 0.5 sin(2π t) m/s, which
//! rebuilds K̂ at every step; `gain`: an explicit output-feedback law u = −K y instead of
//! (21), K = (0.3 N, 0.01) on y = (tip w, root bending moment), actuator at x/L = 0.5). Under valgrind, set `PIPEFLOW_CPU=baseline`:
//! valgrind 3.19 does not decode every instruction of the AVX2 code path.

use pipe_core::control::sensors::{Feedback, Gain, Output, Sensing};
use pipe_core::control::{ControlLaw, Weighting};
use pipe_core::numerics::newmark::GeneralizedAlpha;
use pipe_core::spec::{Control, Corrector, Cpu, FlowSpeed, Integrator};
use pipe_core::statics::linear_tip_shape;
use pipe_core::step::Stepper;
use pipe_core::{Formulation, Pipe, Simulation, Start};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let num = |i: usize, default: usize| {
        args.get(i)
            .map_or(default, |a| a.parse().expect("an integer"))
    };
    let (n_el, n_steps) = (num(0, 10), num(1, 1000));
    let flag = |f: &str| args.iter().skip(2).any(|a| a == f);
    let control = flag("control");
    let mut p = Pipe::lin_tsai_1997();
    p.n_elements = n_el;
    let mut sim = Simulation::paper(p.clone(), 22.0, n_steps.max(1));
    // the code path, read here at the boundary as the Python binding does
    sim.cpu = Cpu::parse(
        "PIPEFLOW_CPU",
        &std::env::var("PIPEFLOW_CPU").unwrap_or_default(),
    )
    .expect("PIPEFLOW_CPU is 'auto' or 'baseline'");
    sim.start = if flag("static") {
        // the non-linear static start of `pipeflow.simulate(initial_tip_displacement=0.05)`
        Start::StaticTip(0.05)
    } else {
        Start::Displacement(linear_tip_shape(&p, 1e-3))
    };
    if flag("accurate") {
        sim.formulation = Formulation::Consistent;
        sim.integrator = Integrator::GeneralizedAlpha(GeneralizedAlpha::new(0.9).expect("ρ∞"));
        sim.iterations = 4;
        sim.corrector = Corrector::Newton;
    }
    if flag("unsteady") {
        let v = |k: usize| 22.0 + 0.5 * (2.0 * std::f64::consts::PI * k as f64 * sim.dt).sin();
        sim.flow_speed = FlowSpeed::Sampled((0..=n_steps.max(1)).map(v).collect());
    }
    let gain = flag("gain");
    sim.control = if gain {
        Some(Control {
            law: ControlLaw::Gain,
            feedback: Feedback {
                gain: Some(Gain {
                    rows: 1,
                    cols: 2,
                    values: vec![0.3, 0.01],
                }),
                sensing: Sensing::Outputs(vec![
                    Output::parse("tip_w").expect("an output"),
                    Output::parse("moment@0").expect("an output"),
                ]),
                ..Feedback::default()
            },
            ..Control::instantaneous(vec![0.5], 1.0, 1.0)
        })
    } else {
        control.then(|| Control {
            weighting: if flag("consistent") {
                Weighting::Consistent
            } else {
                Weighting::Nodal
            },
            ..Control::instantaneous(vec![0.5], 6.0, 1.0)
        })
    };
    if flag("run") {
        // the whole run: recording (every channel) and the diagnostics included
        let out = sim.run().expect("finite run");
        println!("{} samples", out.trajectory.len());
        return;
    }
    let mut s = Stepper::new(&sim).expect("valid set-up");
    for _ in 0..n_steps {
        s.step(0.0).expect("finite state");
    }
    println!(
        "{n_el} elements, {n_steps} steps{}, tip w = {:e} m, pivoted LU: {}, AVX2: {}",
        if control || gain { " (controlled)" } else { "" },
        s.displacement()[3 * n_el - 2],
        s.pivoted(),
        s.uses_avx2()
    );
}
