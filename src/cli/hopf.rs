use super::on_aircraft::AircraftArgs;
use super::{CliError, CliResult, ModelArgs};
use clap::Args;
use nose_gear_shimmy::onset::{hopf_points, unstable_roots, DEFAULT_SCAN};
use nose_gear_shimmy::time_history::DEFAULT_LOAD;
use shimmy_aircraft::on_aircraft::onset_on_aircraft;

#[derive(Args)]
pub struct HopfArgs {
    #[command(flatten)]
    model: ModelArgs,
    /// One JSON object on standard output.
    #[arg(long)]
    json: bool,
    /// Lowest speed scanned (m/s).
    #[arg(long, default_value_t = DEFAULT_SCAN.0, allow_hyphen_values = true)]
    from: f64,
    /// Highest speed scanned (m/s).
    #[arg(long, default_value_t = DEFAULT_SCAN.1, allow_hyphen_values = true)]
    to: f64,
    /// Vertical load F_z (N).
    #[arg(long, default_value_t = DEFAULT_LOAD, allow_hyphen_values = true)]
    load: f64,
    /// The gear under the example aircraft (docs/aircraft.md): its onset there, beside
    /// the onset on a rigid mount at the aircraft's nose-wheel load.
    #[arg(long = "on-aircraft", conflicts_with = "load")]
    on_aircraft: bool,
    #[command(flatten)]
    aircraft: AircraftArgs,
}

/// `--on-aircraft`: the Hopf points of the coupled system and of the rigid mount.
fn on_aircraft(args: &HopfArgs) -> CliResult {
    let p = args.model.parameters()?;
    let aircraft = args.aircraft.parameters()?;
    let range = (args.from, args.to);
    let first_coupled =
        onset_on_aircraft(&p, &aircraft, range).map_err(|e| CliError::Usage(e.to_string()))?;
    let load = aircraft.nose_load();
    let rigid = hopf_points(&p, load, range).map_err(|e| CliError::Usage(e.to_string()))?;
    let first_rigid = rigid.iter().find(|h| h.destabilising());
    let hz = |w: f64| w / (2.0 * std::f64::consts::PI);
    if args.json {
        let obj = serde_json::json!({
            "tyre": p.tyre.cli_name(),
            "nose_load": load,
            "on_aircraft": first_coupled.map(|h| serde_json::json!({
                "hopf_speed": h.speed, "omega": h.omega, "frequency_hz": hz(h.omega),
                "criticality": h.criticality.as_str(),
            })),
            "rigid_mount": first_rigid.map(|h| serde_json::json!({
                "hopf_speed": h.speed, "omega": h.omega, "frequency_hz": hz(h.omega),
                "criticality": h.criticality.as_str(),
            })),
            "scan": [args.from, args.to],
        });
        println!("{obj}");
        return Ok(());
    }
    println!(
        "tyre model: {}; nose-wheel load of the example aircraft: {load:.1} N",
        p.tyre
    );
    match first_coupled {
        Some(h) => println!(
            "on the aircraft: loss of stability at V = {:.6} m/s, omega = {:.4} rad/s ({:.4} Hz), {}",
            h.speed,
            h.omega,
            hz(h.omega),
            h.criticality.as_str()
        ),
        None => println!("on the aircraft: no loss of stability between {} and {} m/s", args.from, args.to),
    }
    match first_rigid {
        Some(h) => println!(
            "on a rigid mount: loss of stability at V = {:.6} m/s, omega = {:.4} rad/s ({:.4} Hz), {}",
            h.speed,
            h.omega,
            hz(h.omega),
            h.criticality.as_str()
        ),
        None => println!("on a rigid mount: no loss of stability between {} and {} m/s", args.from, args.to),
    }
    Ok(())
}

pub fn run(args: &HopfArgs) -> CliResult {
    if args.on_aircraft {
        return on_aircraft(args);
    }
    if !args.aircraft.assignments.is_empty() {
        return Err(CliError::Usage("--aircraft needs --on-aircraft".into()));
    }
    let p = args.model.parameters()?;
    let points = hopf_points(&p, args.load, (args.from, args.to))
        .map_err(|e| CliError::Usage(e.to_string()))?;
    let onset = points.iter().find(|h| h.destabilising());
    let count =
        |v: f64| unstable_roots(&p, args.load, v).map_err(|e| CliError::Failed(e.to_string()));
    let (unstable_from, unstable_to) = (count(args.from)?, count(args.to)?);
    if args.json {
        let crossings: Vec<_> = points
            .iter()
            .map(|h| {
                serde_json::json!({
                    "speed": h.speed,
                    "omega": h.omega,
                    "criticality": h.criticality.as_str(),
                    "first_lyapunov": h.first_lyapunov,
                    "destabilising": h.destabilising(),
                })
            })
            .collect();
        let obj = serde_json::json!({
            "tyre": p.tyre.cli_name(),
            "hopf_speed": onset.map(|h| h.speed),
            "omega": onset.map(|h| h.omega),
            "frequency_hz": onset.map(|h| h.omega / (2.0 * std::f64::consts::PI)),
            "criticality": onset.map(|h| h.criticality.as_str()),
            "first_lyapunov": onset.map(|h| h.first_lyapunov),
            "scan": [args.from, args.to],
            "unstable_roots_at_scan_ends": [unstable_from, unstable_to],
            "crossings": crossings,
        });
        println!("{obj}");
    } else {
        println!("tyre model: {}", p.tyre);
        if points.is_empty() {
            let verdict = if unstable_from == 0 {
                "stable"
            } else {
                "unstable (shimmy)"
            };
            println!(
                "no crossing of the imaginary axis between {} and {} m/s: straight running is {verdict} throughout",
                args.from, args.to
            );
        }
        for h in &points {
            println!(
                "{} at V = {:.6} m/s: omega = {:.4} rad/s ({:.4} Hz), first Lyapunov coefficient {:.4e} -> {}",
                if h.destabilising() { "loss of stability" } else { "regain of stability" },
                h.speed,
                h.omega,
                h.omega / (2.0 * std::f64::consts::PI),
                h.first_lyapunov,
                h.criticality.as_str()
            );
        }
    }
    Ok(())
}
