//! Runs one long simulation for profiling: `cargo run --release --example profile_sim -- somieski`.
use nose_gear_shimmy::model::Inputs;
use nose_gear_shimmy::params::{Parameters, TyreKind};
use nose_gear_shimmy::Simulation;

fn main() {
    let tyre = match std::env::args().nth(1).as_deref() {
        Some("von-schlippe") => TyreKind::VON_SCHLIPPE,
        _ => TyreKind::SOMIESKI,
    };
    let p = Parameters {
        tyre,
        ..Parameters::default()
    };
    let mut sim = Simulation::new(p, Inputs::constant(30.0, 9000.0), 0.0).expect("parameters");
    for k in 1..=100_000 {
        if let Err(e) = sim.advance_to(k as f64 * 1e-3) {
            eprintln!("{e}");
            return;
        }
    }
    println!("{:?} psi = {}", sim.stats(), sim.outputs().psi);
}
