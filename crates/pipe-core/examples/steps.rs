//! Runs a fixed number of uncontrolled steps of the paper pipe at 22 m/s from a 1 mm
//! start, for instruction counting (`valgrind --tool=callgrind`), which is repeatable
//! where wall-clock benchmarks on a shared machine are noisy:
//! `cargo run --release -p pipe-core --example steps -- <n_elements> <n_steps>`.

use pipe_core::newmark::NewmarkParams;
use pipe_core::statics::linear_tip_shape;
use pipe_core::stepper::{Stepper, StepperOptions};
use pipe_core::{Formulation, Model, Pipe};

fn main() {
    let args: Vec<usize> = std::env::args()
        .skip(1)
        .map(|a| a.parse().expect("integers"))
        .collect();
    let (n_el, n_steps) = (
        args.first().copied().unwrap_or(10),
        args.get(1).copied().unwrap_or(1000),
    );
    let mut p = Pipe::lin_tsai_1997();
    p.n_elements = n_el;
    let model = Model::new(p.section(22.0), Formulation::Paper);
    let opts = StepperOptions {
        dt: 1e-3,
        newmark: NewmarkParams::default(),
        iterations: 0,
        control: None,
    };
    let mut s = Stepper::new(model, opts, &linear_tip_shape(&p, 1e-3), 0.0).expect("valid set-up");
    for _ in 0..n_steps {
        s.step(0.0).expect("finite state");
    }
    println!(
        "{n_el} elements, {n_steps} steps, tip w = {:e} m",
        s.displacement()[3 * n_el - 2]
    );
}
