//! The stability search, for profiling (`perf record`) and CPU figures of the band and
//! dense paths:
//!
//! ```text
//! cargo run --release --example search -p pipe-core -- [n_elements] [v_max] [auto|band|dense] [beta]
//! ```
//! Without `beta`: every boundary of the paper's pipe for v in (0, v_max] m/s (default 100
//! elements, 100 m/s). With `beta`: the dimensionless pipe (EI = L = μp + μf = 1) of mass
//! ratio β for u in (0, v_max], printing the scan's steps and eigen-solves.
use pipe_core::linear::{self, Method, Search, SpeedFamily};
use pipe_core::model::params::Pipe;
use pipe_core::monitor::Monitor;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let n: usize = args.get(1).map_or(100, |a| a.parse().expect("n_elements"));
    let v_max: f64 = args.get(2).map_or(100.0, |a| a.parse().expect("v_max"));
    let method = args
        .get(3)
        .map_or(Method::Auto, |a| Method::from_name(a).expect("method"));
    let search = Search {
        method,
        ..Search::default()
    };
    let t = std::time::Instant::now();
    if let Some(beta) = args.get(4) {
        let family =
            SpeedFamily::dimensionless(beta.parse().expect("beta"), n).expect("dimensionless pipe");
        let sc =
            linear::scan(&family, v_max, "u_max", &search, false, &Monitor::new()).expect("search");
        println!(
            "{:.4} s: {} steps, {} eigen-solves, {:?}",
            t.elapsed().as_secs_f64(),
            sc.steps,
            sc.eigen_solves,
            sc.boundaries
        );
        return;
    }
    let mut pipe = Pipe::lin_tsai_1997();
    pipe.n_elements = n;
    let family = SpeedFamily::pipe(&pipe);
    let b = linear::stability_boundaries(&family, v_max, "v_max", &search, &Monitor::new())
        .expect("search");
    println!("{:.3} s: {b:?}", t.elapsed().as_secs_f64());
}
