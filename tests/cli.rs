//! The `shimmy` command line as a user meets it: output formats and refusals.

use nose_gear_shimmy::params::TyreKind;
use std::process::Command;

fn shimmy(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_shimmy"))
        .args(args)
        .output()
        .expect("run shimmy");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn bad_input_exits_non_zero_with_one_line_naming_the_problem() {
    let unused_tyre_code = format!("tyreModel={}", TyreKind::all().len() + 1);
    let cases: &[(&[&str], &str)] = &[
        (&["simulate", "--speed", "30", "--set", "sigma=-1"], "sigma"),
        (&["simulate", "--speed", "30", "--set", "a=nan"], "'a'"),
        (&["simulate", "--speed", "30", "--set", "bogus=1"], "bogus"),
        (&["simulate", "--speed", "-5"], "--speed"),
        (
            &["simulate", "--speed", "30", "--set", "sigma"],
            "NAME=VALUE",
        ),
        (
            &["simulate", "--speed", "30", "--tyre", "pirelli"],
            "pirelli",
        ),
        (&["simulate", "--speed-ramp", "10:-3"], "speed"),
        (
            &["simulate", "--speed", "30", "--duration", "-1"],
            "duration",
        ),
        (&["hopf", "--set", "Iz=0"], "Iz"),
        (&["hopf", "--set", "alphaF=0"], "alphaF"),
        (&["hopf", "--from", "50", "--to", "10"], "range"),
        (&["hopf", "--set", &unused_tyre_code], "tyreModel"),
    ];
    for (args, needle) in cases {
        let (code, stdout, stderr) = shimmy(args);
        assert_ne!(code, 0, "{args:?} succeeded");
        assert!(
            !stderr.contains("panicked") && !stderr.contains("RUST_BACKTRACE"),
            "{args:?}: {stderr}"
        );
        let lines: Vec<&str> = stderr.lines().collect();
        assert_eq!(lines.len(), 1, "{args:?}: {stderr}");
        assert!(
            lines[0].contains(needle),
            "{args:?}: '{}' lacks '{needle}'",
            lines[0]
        );
        assert!(stdout.is_empty(), "{args:?} printed {stdout}");
    }
}

#[test]
fn simulate_writes_the_documented_csv_on_the_exact_time_grid() {
    let (code, stdout, stderr) = shimmy(&[
        "simulate",
        "--speed",
        "30",
        "--duration",
        "0.05",
        "--output-interval",
        "0.01",
    ]);
    assert_eq!(code, 0, "{stderr}");
    let mut lines = stdout.lines();
    assert_eq!(lines.next(), Some("time,psi,psiDot,y,alpha,Fy,Mz"));
    let times: Vec<f64> = lines
        .map(|l| l.split(',').next().unwrap().parse().unwrap())
        .collect();
    assert_eq!(times.len(), 6);
    for (k, t) in times.iter().enumerate() {
        assert_eq!(*t, k as f64 * 0.01);
    }
}

#[test]
fn hopf_json_gives_the_onset_to_better_than_1e_4_m_s() {
    for (tyre, lo, hi) in [("somieski", 18.0, 19.0), ("von-schlippe", 19.0, 20.0)] {
        let (code, stdout, stderr) = shimmy(&["hopf", "--tyre", tyre, "--json"]);
        assert_eq!(code, 0, "{stderr}");
        let v: serde_json::Value = serde_json::from_str(stdout.trim()).expect("one JSON object");
        assert_eq!(v["tyre"], tyre);
        let speed = v["hopf_speed"].as_f64().unwrap();
        assert!(speed > lo && speed < hi, "{tyre}: {speed}");
        assert!(v["omega"].as_f64().unwrap() > 0.0);
        assert_eq!(v["criticality"], "supercritical");
        // Re-running on a narrowed scan must land on the same point: the value does not
        // depend on the scan grid to 1e-4 m/s.
        let (_, narrow, _) = shimmy(&[
            "hopf",
            "--tyre",
            tyre,
            "--json",
            "--from",
            &format!("{}", speed - 0.37),
            "--to",
            &format!("{}", speed + 0.81),
        ]);
        let w: serde_json::Value = serde_json::from_str(narrow.trim()).unwrap();
        assert!((w["hopf_speed"].as_f64().unwrap() - speed).abs() < 1e-6);
    }
    // The Somieski value against the Routh–Hurwitz closed form computed in crates/core/tests/onset.rs.
    let (_, stdout, _) = shimmy(&["hopf", "--json"]);
    let v: serde_json::Value = serde_json::from_str(stdout.trim()).unwrap();
    assert!((v["hopf_speed"].as_f64().unwrap() - 18.642980316).abs() < 1e-4);
}

#[test]
fn both_von_schlippe_sign_conventions_and_the_linear_structure_work() {
    for extra in [
        vec!["--set", "vonSchlippeKinematics=2"],
        vec!["--set", "b1=1e5", "--set", "b3=0", "--set", "b2=0"],
    ] {
        for tyre in ["somieski", "von-schlippe"] {
            let mut args = vec!["hopf", "--json", "--tyre", tyre];
            args.extend(extra.iter());
            let (code, stdout, stderr) = shimmy(&args);
            assert_eq!(code, 0, "{args:?}: {stderr}");
            let v: serde_json::Value = serde_json::from_str(stdout.trim()).unwrap();
            assert!(v["hopf_speed"].as_f64().is_some(), "{args:?}: {stdout}");
        }
    }
}

#[test]
fn simulate_streams_its_samples_so_memory_does_not_grow_with_the_duration() {
    // 1000 s of von Schlippe at 1 ms: a million rows (137 MB of CSV), which held in
    // memory took 231 MB. Measured as the child's VmHWM (the peak of its own address
    // space, which exec starts afresh), read until it exits: wait4's ru_maxrss also
    // counts the pages the child shared with this test process between fork and exec,
    // which grow with whatever the tests running beside it hold (20-38 MB seen).
    let mut child = Command::new(env!("CARGO_BIN_EXE_shimmy"))
        .args([
            "simulate",
            "--tyre",
            "von-schlippe",
            "--speed",
            "30",
            "--duration",
            "1000",
        ])
        .stdout(std::process::Stdio::null())
        .spawn()
        .expect("shimmy runs");
    let status_file = format!("/proc/{}/status", child.id());
    let mut peak_kb: Option<u64> = None;
    let status = loop {
        let hwm = std::fs::read_to_string(&status_file).ok().and_then(|text| {
            text.lines()
                .find_map(|l| l.strip_prefix("VmHWM:"))
                .and_then(|v| v.trim().trim_end_matches("kB").trim().parse::<u64>().ok())
        });
        if let Some(kb) = hwm {
            peak_kb = Some(peak_kb.map_or(kb, |p| p.max(kb)));
        }
        if let Some(status) = child.try_wait().expect("wait") {
            break status;
        }
        std::thread::sleep(std::time::Duration::from_millis(2));
    };
    assert!(status.success());
    let peak_mb = peak_kb.expect("VmHWM read at least once") as f64 / 1024.0;
    eprintln!("shimmy simulate, 1000 s: peak RSS {peak_mb:.1} MB");
    assert!(peak_mb < 20.0, "peak RSS {peak_mb:.1} MB");
}

#[test]
fn simulate_plots_psi_fy_and_mz_with_the_speed_axis_when_it_ramps() {
    let dir = std::env::temp_dir().join(format!("shimmy-plot-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let png = dir.join("ramp.png");
    let svg_ramp = dir.join("ramp.svg");
    let svg_constant = dir.join("constant.svg");
    let csv = dir.join("ramp.csv");
    let (code, _, err) = shimmy(&[
        "simulate",
        "--speed-ramp",
        "10:40",
        "--duration",
        "3",
        "--csv",
        csv.to_str().unwrap(),
        "--plot",
        png.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let bytes = std::fs::read(&png).unwrap();
    assert!(bytes.starts_with(b"\x89PNG\r\n\x1a\n") && bytes.len() > 20_000);
    assert!(csv.is_file(), "the CSV is written as well");
    for (path, speed) in [(&svg_ramp, "--speed-ramp"), (&svg_constant, "--speed")] {
        let value = if speed == "--speed" { "30" } else { "10:40" };
        let (code, _, err) = shimmy(&[
            "simulate",
            speed,
            value,
            "--duration",
            "1",
            "--tyre",
            "von-schlippe",
            "--plot",
            path.to_str().unwrap(),
        ]);
        assert_eq!(code, 0, "{err}");
    }
    let ramp = std::fs::read_to_string(&svg_ramp).unwrap();
    let constant = std::fs::read_to_string(&svg_constant).unwrap();
    for text in [
        "yaw angle",
        "side force F_y",
        "aligning moment M_z",
        "von Schlippe",
    ] {
        assert!(ramp.contains(text) && constant.contains(text), "{text}");
    }
    assert!(ramp.contains("forward speed V"));
    assert!(
        !constant.contains("forward speed V"),
        "no speed axis at constant speed"
    );
    // A file name the plotter cannot write is refused before anything is written.
    let bad = dir.join("figure.pdf");
    let csv_bad = dir.join("bad.csv");
    let (code, _, err) = shimmy(&[
        "simulate",
        "--speed",
        "30",
        "--csv",
        csv_bad.to_str().unwrap(),
        "--plot",
        bad.to_str().unwrap(),
    ]);
    assert_eq!(code, 2);
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert!(err.contains("must end in .png or .svg"));
    assert!(!bad.exists() && !csv_bad.exists());
    std::fs::remove_dir_all(&dir).unwrap();
}

/// `--input` couples the gear to an airframe: the CSV gains the airframe loads, and at
/// t = 0 (ψ = ψ0, ψ̇ = 0) MzAirframe = c (0 − δ̇) + k(ψ0 − δ) − T_s by hand.
#[test]
fn coupling_inputs_add_the_airframe_loads_to_the_table() {
    let (code, out, err) = shimmy(&[
        "simulate",
        "--speed",
        "30",
        "--duration",
        "0.01",
        "--output-interval",
        "0.005",
        "--input",
        "steeringTorque=50",
        "--input",
        "steeringAngle=0:0.1",
    ]);
    assert_eq!(code, 0, "{err}");
    let mut lines = out.lines();
    assert_eq!(
        lines.next(),
        Some("time,psi,psiDot,y,alpha,Fy,Mz,FxAirframe,FyAirframe,MzAirframe")
    );
    let first: Vec<f64> = lines
        .next()
        .unwrap()
        .split(',')
        .map(|x| x.parse().unwrap())
        .collect();
    let p = nose_gear_shimmy::params::Parameters::default();
    let psi = p.psi0;
    let stiffness = ((p.b3 * psi + p.b2) * psi + p.b1) * psi + p.b0;
    let steering_rate = 0.1 / 0.01;
    let expected = p.c * (0.0 - steering_rate) + stiffness - 50.0;
    assert!(
        (first[9] - expected).abs() <= 1e-12 * expected.abs(),
        "{} against {expected}",
        first[9]
    );
    // Without --input the table is the uncoupled one.
    let (_, plain, _) = shimmy(&["simulate", "--speed", "30", "--duration", "0.01"]);
    assert!(plain.starts_with("time,psi,psiDot,y,alpha,Fy,Mz\n"));
    let (code, _, err) = shimmy(&["simulate", "--speed", "30", "--input", "yaw=1"]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("unknown input") && err.contains("vLat, yawRate"),
        "{err}"
    );
}

/// `hopf --on-aircraft`: the onset under the example aircraft beside the rigid mount's at
/// the aircraft's nose-wheel load, which `hopf --load` gives on its own; von Schlippe is
/// refused with the reason.
#[test]
fn hopf_on_the_aircraft_prints_both_onsets() {
    let (code, out, err) = shimmy(&["hopf", "--on-aircraft", "--json"]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let (on, rigid) = (&v["on_aircraft"], &v["rigid_mount"]);
    let load = v["nose_load"].as_f64().unwrap();
    let (_, plain, _) = shimmy(&["hopf", "--json", "--load", &load.to_string()]);
    let plain: serde_json::Value = serde_json::from_str(&plain).unwrap();
    assert_eq!(rigid["hopf_speed"], plain["hopf_speed"]);
    let (a, r) = (
        on["hopf_speed"].as_f64().unwrap(),
        rigid["hopf_speed"].as_f64().unwrap(),
    );
    assert!(a < r && r - a < 0.1, "{a} {r}");
    let (code, _, err) = shimmy(&["hopf", "--on-aircraft", "--tyre", "von-schlippe"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("memoryless"), "{err}");
}
