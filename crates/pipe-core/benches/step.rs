//! `cargo bench -p pipe-core --features bench`: K̂ assembly + band LU, one step at 10/40/100/200 elements,
//! a controlled step and a 900-step controlled run, against one dense faer LU of K̂.
//!
//! The paper pipe at 22 m/s (post-critical, uncontrolled: the motion grows), started from
//! the linear static shape scaled to a 1 mm tip. The state is reset to that start every
//! 500 steps (`Stepper::copy_state_from`, not timed, no allocation), so it stays small
//! and finite however many iterations criterion asks for.

use criterion::{criterion_group, criterion_main, Bencher, Criterion};
use pipe_core::spec::{Control, Simulation, Start};
use pipe_core::step::Stepper;
use pipe_core::Pipe;
use std::hint::black_box;
use std::time::{Duration, Instant};

const RESET: u64 = 500;

fn bench_steps(b: &mut Bencher, proto: &Stepper) {
    let mut s = proto.clone();
    b.iter_custom(|iters| {
        let mut total = Duration::ZERO;
        let mut done = 0;
        while done < iters {
            s.copy_state_from(proto);
            let k = (iters - done).min(RESET);
            let t0 = Instant::now();
            for _ in 0..k {
                s.step(black_box(0.0)).unwrap();
            }
            total += t0.elapsed();
            done += k;
        }
        total
    })
}

/// The paper pipe at 22 m/s, Δt = 1 ms, from the linear static shape with a 1 mm tip.
fn simulation(n_el: usize, control: bool, n_steps: usize) -> Simulation {
    let mut p = Pipe::lin_tsai_1997();
    p.n_elements = n_el;
    let mut sim = Simulation::paper(p.clone(), 22.0, n_steps);
    sim.start = Start::Displacement(pipe_core::statics::linear_tip_shape(&p, 1e-3));
    sim.control = control.then(|| Control::instantaneous(vec![0.5], 6.0, 1.0));
    sim
}

fn stepper(n_el: usize, control: bool) -> Stepper {
    Stepper::new(&simulation(n_el, control, 1)).unwrap()
}

fn benches(c: &mut Criterion) {
    // K̂ assembly + band LU, and one dense faer LU of the same K̂, at 10 elements
    let s10 = stepper(10, false);
    let mut band = s10.band_workspace();
    c.bench_function("khat_assemble_factor/10", |b| {
        b.iter(|| {
            s10.effective_stiffness(black_box(s10.displacement()), &mut band);
            black_box(band.factor())
        })
    });
    s10.effective_stiffness(s10.displacement(), &mut band);
    let n = band.n();
    let dense = faer::Mat::<f64>::from_fn(n, n, |i, j| band.get(i, j));
    c.bench_function("dense_faer_lu/30x30", |b| {
        b.iter(|| black_box(black_box(&dense).partial_piv_lu()))
    });

    let mut g = c.benchmark_group("step");
    for n_el in [10usize, 40, 100, 200] {
        let s = stepper(n_el, false);
        g.bench_function(format!("uncontrolled/{n_el}"), |b| bench_steps(b, &s));
    }
    let s = stepper(10, true);
    g.bench_function("controlled/10", |b| bench_steps(b, &s));
    g.finish();

    // a whole run: start, 900 steps, the default (full) record
    let sim = simulation(10, true, 900);
    c.bench_function("run_900_controlled/10", |b| {
        b.iter(|| black_box(sim.run().unwrap()))
    });
}

criterion_group! {
    name = step;
    config = Criterion::default()
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(2))
        .sample_size(20);
    targets = benches
}
criterion_main!(step);
