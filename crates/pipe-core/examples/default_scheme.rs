//! The paper's pipe at 22 m/s (above its critical speed, 21.2 m/s) on pipeflow's default
//! scheme, with and without the paper's control law (21), from plain Rust:
//!
//! ```text
//! cargo run --release -p pipe-core --example default_scheme
//! ```
//!
//! `Simulation::accurate` holds the numbers of `pipeflow.Simulation`'s defaults (the
//! consistent formulation, generalized-α with ρ∞ = 0.9, at most 4 Newton passes per step,
//! Δt = 1 ms, the static start with tip w = 0.05 m).

use pipe_core::spec::Control;
use pipe_core::{Pipe, Simulation};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let n_steps = 900; // 0.9 s at Δt = 1 ms
    let free = Simulation::accurate(Pipe::lin_tsai_1997(), 22.0, n_steps);
    let mut controlled = free.clone();
    // law (21) at mid-span, Q*/W = 6 (the paper's Fig. 8 case)
    controlled.control = Some(Control::instantaneous(vec![0.5], 6.0, 1.0));
    for (name, sim) in [("uncontrolled", &free), ("controlled", &controlled)] {
        sim.validate()?;
        let out = sim.run().map_err(|f| f.error)?;
        let tip = out.trajectory.tip.as_ref().ok_or("the tip is recorded")?;
        let w_end = tip[tip.len() - 2]; // (u, w, θ) of the last sample
        println!(
            "{name:>12}: tip w at t = 0.9 s = {w_end:+.3e} m, {} steps, {} solves, cost {:.4e}",
            out.stats.steps, out.stats.solves, out.cost
        );
    }
    Ok(())
}
