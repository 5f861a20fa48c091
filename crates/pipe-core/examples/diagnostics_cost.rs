//! The paper's controlled 10-element run (22 m/s, Δt = 1 ms, law (21) at x/L = 0.5,
//! Q*/W = 6, nodal weighting, from the 0.05 m static start), for instruction counting of
//! the run diagnostics (`benches/diagnostics_cost.py` counts the whole Python call):
//!
//! ```text
//! PIPEFLOW_CPU=baseline valgrind --tool=callgrind \
//!     target/release/examples/diagnostics_cost <n_steps> [run|steps]
//! ```
//!
//! `run`: [`Simulation::run`] recording the tip only, with the diagnostics; `steps`: the
//! same number of bare [`Stepper::step`] calls. Per step = the difference of two run
//! lengths; the diagnostics (and the tip record) cost the difference of the two modes.

use pipe_core::spec::{Control, Cpu, Record, Start};
use pipe_core::step::Stepper;
use pipe_core::{Pipe, Simulation};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let n_steps: usize = args
        .first()
        .map_or(1000, |a| a.parse().expect("an integer"));
    let mut sim = Simulation::paper(Pipe::lin_tsai_1997(), 22.0, n_steps.max(1));
    sim.cpu = Cpu::parse(
        "PIPEFLOW_CPU",
        &std::env::var("PIPEFLOW_CPU").unwrap_or_default(),
    )
    .expect("PIPEFLOW_CPU is 'auto' or 'baseline'");
    sim.start = Start::StaticTip(0.05);
    sim.control = Some(Control::instantaneous(vec![0.5], 6.0, 1.0));
    sim.record = Record::parse(&["tip"], 1).expect("a channel");
    if args.get(1).map(String::as_str) == Some("steps") {
        let mut s = Stepper::new(&sim).expect("a valid simulation");
        for _ in 0..n_steps {
            s.step(0.0).expect("a finite step");
        }
        println!("tip w = {:.6e} m", s.displacement()[3 * 10 - 2]);
    } else {
        let out = sim.run().map_err(|f| f.error).expect("a finite run");
        println!(
            "energy residual = {:.3e} 1/s",
            out.diagnostics.energy_residual
        );
    }
}
