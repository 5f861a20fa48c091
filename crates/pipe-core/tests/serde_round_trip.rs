//! With `--features serde`: the spec and the results serialise and come back equal.
#![cfg(feature = "serde")]

use pipe_core::run::Outcome;
use pipe_core::spec::{Control, Simulation};
use pipe_core::Pipe;

#[test]
fn a_spec_and_its_results_round_trip_through_json() {
    let mut sim = Simulation::accurate(Pipe::lin_tsai_1997(), 22.0, 20);
    sim.control = Some(Control::instantaneous(vec![0.5], 6.0, 1.0));
    let text = serde_json::to_string(&sim).unwrap();
    let back: Simulation = serde_json::from_str(&text).unwrap();
    assert_eq!(back, sim);

    let out = sim.run().unwrap();
    let text = serde_json::to_string(&out).unwrap();
    let back: Outcome = serde_json::from_str(&text).unwrap();
    // every sample, counter and diagnostic comes back bit for bit (JSON keeps f64 exactly)
    assert_eq!(back.trajectory.t, out.trajectory.t);
    assert_eq!(back.trajectory.tip, out.trajectory.tip);
    assert_eq!(back.trajectory.d, out.trajectory.d);
    assert_eq!(back.stats, out.stats);
    assert_eq!(back.diagnostics, out.diagnostics);
    assert_eq!(back.cost.to_bits(), out.cost.to_bits());
    // and it is the run of the spec that came back
    assert_eq!(back.trajectory.tip, sim.run().unwrap().trajectory.tip);
}
