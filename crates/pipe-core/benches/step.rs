//! `cargo bench -p pipe-core`: K̂ assembly + band LU, one step at 10/40/100/200 elements,
//! a controlled step and a 900-step controlled run, against one dense faer LU of K̂.
//!
//! The paper pipe at 22 m/s (post-critical, uncontrolled: the motion grows), started from
//! the linear static shape scaled to a 1 mm tip. The state is reset to that start every
//! 500 steps (`Stepper::copy_state_from`, not timed, no allocation), so it stays small
//! and finite however many iterations criterion asks for.

use criterion::{criterion_group, criterion_main, BatchSize, Bencher, Criterion};
use pipe_core::control::{ControlLaw, ControlSpec};
use pipe_core::newmark::NewmarkParams;
use pipe_core::stepper::{run, Stepper, StepperOptions, Trajectory};
use pipe_core::{Formulation, Model, Pipe};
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

fn stepper(n_el: usize, control: bool) -> Stepper {
    let mut p = Pipe::lin_tsai_1997();
    p.n_elements = n_el;
    let model = Model::new(p.section(22.0), Formulation::Paper);
    let control = control.then(|| {
        ControlSpec::new(&[0.5], n_el, 6.0, 1.0, 0.0, None, ControlLaw::Instantaneous).unwrap()
    });
    let opts = StepperOptions {
        dt: 1e-3,
        newmark: NewmarkParams::default(),
        iterations: 0,
        control,
    };
    Stepper::new(
        model,
        opts,
        &pipe_core::statics::linear_tip_shape(&p, 1e-3),
        0.0,
    )
    .unwrap()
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

    c.bench_function("run_900_controlled/10", |b| {
        b.iter_batched_ref(
            || {
                let s = s.clone();
                let tr = Trajectory::new(&s, 901);
                (s, tr)
            },
            |(s, tr)| run(s, 900, None, tr).unwrap(),
            BatchSize::SmallInput,
        )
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
