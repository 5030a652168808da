//! `shimmy study`: designs, per-case statuses, determinism, malformed input, statistics.
//! Expected values come from separate runs of other subcommands, from the design's
//! definition or from formulas worked out by hand, not from the study code itself.

use nose_gear_shimmy::analysis::study::{
    average_ranks, latin_hypercube, sobol_points, srrc, wilson_interval, Z95,
};
use std::collections::HashMap;
use std::path::PathBuf;
use std::process::Command;

fn shimmy_env(args: &[&str], env: &[(&str, &str)]) -> (i32, String, String) {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_shimmy"));
    cmd.args(args);
    for (k, v) in env {
        cmd.env(k, v);
    }
    let out = cmd.output().expect("run shimmy");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn shimmy(args: &[&str]) -> (i32, String, String) {
    shimmy_env(args, &[])
}

/// A fresh scratch directory for one test.
fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("shimmy-study-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("scratch dir");
    dir
}

/// The fields of one CSV line (RFC 4180 quoting; the results have no line breaks
/// inside fields).
fn fields(line: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut field = String::new();
    let mut quoted = false;
    let mut chars = line.chars().peekable();
    while let Some(c) = chars.next() {
        match (c, quoted) {
            ('"', true) if chars.peek() == Some(&'"') => {
                field.push('"');
                chars.next();
            }
            ('"', _) => quoted = !quoted,
            (',', false) => out.push(std::mem::take(&mut field)),
            (c, _) => field.push(c),
        }
    }
    out.push(field);
    out
}

/// The rows of a results table as column → text maps.
fn rows(csv: &str) -> Vec<HashMap<String, String>> {
    let mut lines = csv.lines();
    let header = fields(lines.next().expect("header"));
    lines
        .map(|l| {
            let f = fields(l);
            assert_eq!(f.len(), header.len(), "{l}");
            header.iter().cloned().zip(f).collect()
        })
        .collect()
}

fn num(row: &HashMap<String, String>, col: &str) -> f64 {
    row[col]
        .parse()
        .unwrap_or_else(|_| panic!("{col} = '{}' in {row:?}", row[col]))
}

fn study_ok(args: &[&str]) -> (Vec<HashMap<String, String>>, String) {
    let (code, stdout, stderr) = shimmy(args);
    assert_eq!(code, 0, "{args:?}: {stderr}");
    (rows(&stdout), stderr)
}

/// The number after `"key":` in a JSON object, read with Rust's correctly rounded
/// parser (serde_json's default one may be an ulp off).
fn json_number(json: &str, key: &str) -> f64 {
    let tag = format!("\"{key}\":");
    let start = json.find(&tag).unwrap_or_else(|| panic!("{key} in {json}")) + tag.len();
    let text: String = json[start..]
        .chars()
        .take_while(|c| c.is_ascii_digit() || matches!(c, '.' | '-' | '+' | 'e' | 'E'))
        .collect();
    text.parse().unwrap_or_else(|_| panic!("{key} = '{text}'"))
}

/// `shimmy hopf --json` for one parameter set: (onset speed, frequency in Hz,
/// criticality).
fn hopf(tyre: &str, sets: &[String]) -> (f64, f64, String) {
    let mut args = vec!["hopf", "--json", "--tyre", tyre];
    for s in sets {
        args.push("--set");
        args.push(s);
    }
    let (code, stdout, stderr) = shimmy(&args);
    assert_eq!(code, 0, "{stderr}");
    let v: serde_json::Value = serde_json::from_str(&stdout).expect("json");
    (
        json_number(&stdout, "hopf_speed"),
        json_number(&stdout, "frequency_hz"),
        v["criticality"].as_str().expect("criticality").to_string(),
    )
}

#[test]
fn a_grid_of_sigma_gives_the_onsets_of_separate_hopf_runs() {
    for (tyre, range) in [("somieski", "0.2:0.4"), ("von-schlippe", "0.2:0.3")] {
        let spec = format!("sigma={range}");
        let (rows, _) = study_ok(&[
            "study",
            "--tyre",
            tyre,
            "--vary",
            &spec,
            "--design",
            "grid",
            "--samples",
            "5",
        ]);
        assert_eq!(rows.len(), 5);
        let (lo, hi): (f64, f64) = {
            let (a, b) = range.split_once(':').expect("range");
            (a.parse().expect("lo"), b.parse().expect("hi"))
        };
        for (k, row) in rows.iter().enumerate() {
            assert_eq!(row["case"], (k + 1).to_string());
            assert_eq!(row["status"], "ok", "{row:?}");
            assert_eq!(row["tyre"], tyre);
            // The grid: 5 equally spaced values with both ends exact.
            let sigma = num(row, "sigma");
            let expected = if k == 4 {
                hi
            } else {
                lo + (hi - lo) * k as f64 / 4.0
            };
            assert_eq!(sigma, expected);
            let (speed, freq, criticality) = hopf(tyre, &[format!("sigma={}", row["sigma"])]);
            assert_eq!(num(row, "onset_speed"), speed, "{tyre} sigma = {sigma}");
            assert_eq!(num(row, "onset_frequency_hz"), freq);
            assert_eq!(row["onset_criticality"], criticality);
        }
    }
}

#[test]
fn the_default_gear_reproduces_the_documented_onsets_and_the_statuses_are_reported() {
    let dir = scratch("statuses");
    let cases = dir.join("cases.csv");
    // Rows 2..7: the defaults of both tyres (by name and by tyreModel code), the
    // published von Schlippe signs at sigma = 0.4 (unstable at every speed), a tyre code
    // that selects none, an empty cell (the base value).
    std::fs::write(
        &cases,
        "tyre,sigma,cvs\n\
         somieski,0.3,\n\
         von-schlippe,0.3,1.2411e6\n\
         2,,\n\
         von-schlippe,0.4,\n\
         9,0.3,\n\
         ,0.3,\n",
    )
    .expect("write");
    let path = cases.to_string_lossy().into_owned();
    let (rows, _) = study_ok(&["study", "--cases", &path]);
    assert_eq!(rows.len(), 6);
    // docs/model.md: Somieski 18.642980 m/s, von Schlippe (published signs) 19.446551 m/s.
    let close = |row: &HashMap<String, String>, v: f64| {
        assert_eq!(row["status"], "ok", "{row:?}");
        assert!((num(row, "onset_speed") - v).abs() < 1e-6, "{row:?}");
    };
    close(&rows[0], 18.642980);
    close(&rows[1], 19.446551);
    close(&rows[2], 19.446551);
    assert_eq!(rows[2]["tyre"], "von-schlippe");
    assert_eq!(rows[2]["sigma"], "0.3");
    assert_eq!(rows[3]["status"], "unstable", "{:?}", rows[3]);
    assert!(rows[3]["reason"].contains("already unstable at 1 m/s"));
    assert_eq!(rows[3]["onset_speed"], "");
    assert_eq!(rows[4]["status"], "invalid");
    assert!(
        rows[4]["reason"].contains("'tyreModel' = 9"),
        "{:?}",
        rows[4]
    );
    close(&rows[5], 18.642980);

    // Stable throughout a range that ends below the onset.
    let (rows, _) = study_ok(&["study", "--cases", &path, "--to", "15"]);
    assert_eq!(rows[0]["status"], "no_onset");
    assert!(rows[0]["reason"].contains("stable at every speed from 1 to 15 m/s"));
}

#[test]
fn cases_outside_a_parameters_range_are_invalid_and_the_others_computed() {
    let (rows, stderr) = study_ok(&[
        "study",
        "--vary",
        "sigma=-1:0.3",
        "--design",
        "grid",
        "--samples",
        "5",
    ]);
    assert_eq!(rows.len(), 5);
    for row in &rows[..4] {
        assert_eq!(row["status"], "invalid", "{row:?}");
        assert!(
            row["reason"].contains("parameter 'sigma'") && row["reason"].contains("[0.0001, 5] m"),
            "{row:?}"
        );
        assert_eq!(row["onset_speed"], "");
    }
    assert_eq!(rows[4]["status"], "ok");
    assert_eq!(rows[4]["sigma"], "0.3");
    assert!((num(&rows[4], "onset_speed") - 18.642980).abs() < 1e-6);
    assert!(stderr.contains("1 ok, 4 invalid"), "{stderr}");
}

#[test]
fn latin_hypercube_puts_one_sample_in_each_stratum_of_each_parameter() {
    // Through the command line: the values written are in their ranges, one per stratum.
    let n = 40;
    let (rows, _) = study_ok(&[
        "study",
        "--vary",
        "sigma=0.25:0.35",
        "--vary",
        "e=0.05:0.15",
        "--vary",
        "c=5:20",
        "--design",
        "lhs",
        "--samples",
        &n.to_string(),
        "--seed",
        "7",
    ]);
    assert_eq!(rows.len(), n);
    for (name, lo, hi) in [("sigma", 0.25, 0.35), ("e", 0.05, 0.15), ("c", 5.0, 20.0)] {
        let mut strata: Vec<usize> = rows
            .iter()
            .map(|r| {
                let x = num(r, name);
                assert!((lo..=hi).contains(&x), "{name} = {x}");
                (((x - lo) / (hi - lo) * n as f64).floor() as usize).min(n - 1)
            })
            .collect();
        strata.sort_unstable();
        assert_eq!(strata, (0..n).collect::<Vec<_>>(), "{name}");
    }
    // The unit design itself, larger.
    let n = 1000;
    let points = latin_hypercube(n, 4, 123);
    for d in 0..4 {
        let mut strata: Vec<usize> = points
            .iter()
            .map(|p| {
                assert!((0.0..1.0).contains(&p[d]));
                (p[d] * n as f64).floor() as usize
            })
            .collect();
        strata.sort_unstable();
        assert_eq!(strata, (0..n).collect::<Vec<_>>());
    }
    // Another seed, another design; the same seed, the same design.
    assert_ne!(latin_hypercube(n, 4, 124), points);
    assert_eq!(latin_hypercube(n, 4, 123), points);
}

#[test]
fn sobol_points_lie_in_their_ranges_and_are_stratified() {
    let n = 64;
    let (rows, _) = study_ok(&[
        "study",
        "--vary",
        "sigma=0.25:0.35",
        "--vary",
        "cvs=1.0e6:1.5e6",
        "--design",
        "sobol",
        "--samples",
        &n.to_string(),
        "--seed",
        "3",
    ]);
    assert_eq!(rows.len(), n);
    for (name, lo, hi) in [("sigma", 0.25, 0.35), ("cvs", 1.0e6, 1.5e6)] {
        for r in &rows {
            let x = num(r, name);
            assert!(x >= lo && x < hi, "{name} = {x}");
        }
    }
    // The first 2^m points of a (scrambled) Sobol sequence in its first two dimensions
    // are a (0, m, 2)-net in base 2: every box [i/2^a, (i+1)/2^a) x [j/2^b, (j+1)/2^b)
    // with a + b = m holds exactly one point.
    let m = 8;
    let points = sobol_points(1 << m, 2, 99).expect("sobol");
    for a in 0..=m {
        let b = m - a;
        let mut seen = vec![false; 1 << m];
        for p in &points {
            let i = (p[0] * (1 << a) as f64).floor() as usize;
            let j = (p[1] * (1 << b) as f64).floor() as usize;
            let k = (i << b) | j;
            assert!(
                !seen[k],
                "two points in box ({i}, {j}) of {}x{}",
                1 << a,
                1 << b
            );
            seen[k] = true;
        }
    }
    assert_ne!(
        sobol_points(16, 2, 1).expect("sobol"),
        sobol_points(16, 2, 2).expect("sobol")
    );
    let (code, _, stderr) = shimmy(&[
        "study",
        "--vary",
        "sigma=0.2:0.3",
        "--design",
        "sobol",
        "--samples",
        "70000",
    ]);
    assert_ne!(code, 0);
    assert!(stderr.contains("at most 65536"), "{stderr}");
}

#[test]
fn the_results_do_not_depend_on_the_number_of_threads() {
    let runs: &[&[&str]] = &[
        &[
            "study",
            "--vary",
            "sigma=0.25:0.35",
            "--vary",
            "e=0.05:0.15",
            "--design",
            "lhs",
            "--samples",
            "300",
            "--seed",
            "11",
        ],
        &[
            "study",
            "--tyre",
            "von-schlippe",
            "--vary",
            "sigma=0.2:0.35",
            "--vary",
            "cvs=8e5:1.5e6",
            "--design",
            "sobol",
            "--samples",
            "32",
            "--seed",
            "5",
        ],
        &[
            "study",
            "--vary",
            "sigma=0.28:0.32",
            "--design",
            "lhs",
            "--samples",
            "4",
            "--amplitude-at",
            "15,30",
        ],
    ];
    for args in runs {
        let (c1, one, e1) = shimmy_env(args, &[("RAYON_NUM_THREADS", "1")]);
        let (c2, two, e2) = shimmy_env(args, &[("RAYON_NUM_THREADS", "2")]);
        assert_eq!((c1, c2), (0, 0), "{e1}{e2}");
        assert!(e1.contains("on 1 thread(s)") && e2.contains("on 2 thread(s)"));
        assert!(one.lines().count() > 4);
        assert!(
            one == two,
            "{args:?}: output differs between 1 and 2 threads"
        );
        let (_, threads, _) = shimmy(&[*args, &["--threads", "2"]].concat());
        assert!(threads == one);
    }
}

#[test]
fn limit_cycle_amplitudes_agree_with_a_long_simulation() {
    let dir = scratch("amplitude");
    let cases = dir.join("cases.csv");
    std::fs::write(&cases, "sigma\n0.3\n").expect("write");
    let (rows, _) = study_ok(&[
        "study",
        "--cases",
        &cases.to_string_lossy(),
        "--amplitude-at",
        "15,30",
    ]);
    let row = &rows[0];
    assert_eq!(row["status"], "ok", "{row:?}");
    // Below the supercritical onset (18.64 m/s) the gear runs straight.
    assert_eq!(num(row, "amplitude_psi_at_15"), 0.0);
    // At 30 m/s: half the peak-to-peak psi over the last second of a 6 s simulation
    // sampled every 0.1 ms (a sample lies within 2 degrees of phase of each peak).
    let amplitude = num(row, "amplitude_psi_at_30");
    let (code, stdout, stderr) = shimmy(&[
        "simulate",
        "--speed",
        "30",
        "--duration",
        "6",
        "--output-interval",
        "0.0001",
        "--set",
        "sigma=0.3",
    ]);
    assert_eq!(code, 0, "{stderr}");
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for line in stdout.lines().skip(1) {
        let mut f = line.split(',');
        let t: f64 = f.next().and_then(|x| x.parse().ok()).expect("time");
        let psi: f64 = f.next().and_then(|x| x.parse().ok()).expect("psi");
        if t >= 5.0 {
            lo = lo.min(psi);
            hi = hi.max(psi);
        }
    }
    let simulated = 0.5 * (hi - lo);
    assert!(
        (amplitude - simulated).abs() < 2e-4 * simulated,
        "continuation {amplitude} against simulation {simulated}"
    );
}

#[test]
fn malformed_input_stops_with_one_line_naming_the_row_and_column() {
    let dir = scratch("malformed");
    let write = |name: &str, text: &str| {
        let p = dir.join(name);
        std::fs::write(&p, text).expect("write");
        p.to_string_lossy().into_owned()
    };
    let bad_number = write(
        "cases.csv",
        "sigma,cvs\n0.3,1e6\n0.31,1e6\n0.32,1e6\n0.33,1e6\n0.34,1e6\nabc,1e6\n",
    );
    let bad_tyre = write("tyre.csv", "tyre,sigma\nsomieski,0.3\npirelli,0.3\n");
    let bad_column = write("column.csv", "sigma,sgima\n0.3,0.3\n");
    let short_row = write("short.csv", "sigma,cvs\n0.3,1e6\n0.3\n");
    let empty = write("empty.csv", "sigma\n");
    let cases: Vec<(Vec<&str>, String)> = vec![
        (
            vec!["study", "--cases", &bad_number],
            format!("error: {bad_number} row 7, column 'sigma': 'abc' is not a number"),
        ),
        (
            vec!["study", "--cases", &bad_tyre],
            format!("{bad_tyre} row 3, column 'tyre': 'pirelli' is not a tyre model"),
        ),
        (
            vec!["study", "--cases", &bad_column],
            format!("{bad_column} row 1, column 2: 'sgima'"),
        ),
        (
            vec!["study", "--cases", &short_row],
            format!("{short_row} row 3: 1 fields where the header has 2"),
        ),
        (
            vec!["study", "--cases", &empty],
            "has a header but no cases".into(),
        ),
        (
            vec!["study", "--cases", "/nonexistent/cases.csv"],
            "cannot read /nonexistent/cases.csv".into(),
        ),
        (
            vec!["study", "--vary", "sigma=abc:1", "--samples", "3"],
            "'abc' is not a number".into(),
        ),
        (
            vec!["study", "--vary", "bogus=1:2", "--samples", "3"],
            "unknown parameter 'bogus'".into(),
        ),
        (
            vec!["study", "--vary", "sigma=0.3:0.2", "--samples", "3"],
            "LO < HI".into(),
        ),
        (
            vec!["study", "--vary", "tyreModel=1:2", "--samples", "3"],
            "integer code".into(),
        ),
        (vec!["study", "--vary", "sigma=0.2:0.3"], "--samples".into()),
        (vec!["study"], "--cases FILE".into()),
        (
            vec![
                "study",
                "--vary",
                "sigma=0.2:0.3",
                "--samples",
                "3",
                "--limit",
                "200",
            ],
            "--limit".into(),
        ),
        (
            vec!["study", "--cases", &bad_number, "--vary", "sigma=0.2:0.3"],
            "cannot be used with".into(),
        ),
    ];
    for (args, needle) in &cases {
        let (code, stdout, stderr) = shimmy(args);
        assert_ne!(code, 0, "{args:?} succeeded");
        let lines: Vec<&str> = stderr.lines().collect();
        assert_eq!(lines.len(), 1, "{args:?}: {stderr}");
        assert!(
            lines[0].contains(needle.as_str()),
            "{args:?}: '{}' lacks '{needle}'",
            lines[0]
        );
        assert!(!stderr.contains("panicked"), "{stderr}");
        assert!(stdout.is_empty(), "{args:?} printed {stdout}");
    }
}

#[test]
fn wilson_interval_matches_the_hand_computation() {
    // k = 10 of n = 100, z = 1.959964: p = 0.1, z²/n = 0.0384146, 1 + z²/n = 1.0384146;
    // centre (0.1 + 0.0192073)/1.0384146 = 0.1147974; half-width
    // (1.959964/1.0384146)·sqrt(0.0009 + z²/(4n²) = 0.0000960) = 1.887457·0.0315601
    // = 0.0595683: [0.0552291, 0.1743657].
    let (lo, hi) = wilson_interval(10, 100, Z95);
    assert!(
        (lo - 0.0552291).abs() < 1e-7 && (hi - 0.1743657).abs() < 1e-7,
        "{lo} {hi}"
    );
    // k = 0: [0, z²/(n + z²)] = [0, 3.841459/23.841459] for n = 20.
    let (lo, hi) = wilson_interval(0, 20, Z95);
    assert_eq!(lo, 0.0);
    assert!((hi - 3.841459 / 23.841459).abs() < 1e-7, "{hi}");
    // Through the command line: 5 sigma values whose onsets are 16.74, 17.70, 18.64,
    // 19.56 and 20.47 m/s (`shimmy hopf`), 2 of them below 18 m/s. k = 2, n = 5:
    // p = 0.4, z²/n = 0.768291, centre (0.4 + 0.384146)/1.768291 = 0.443449, half-width
    // (1.959964/1.768291)·sqrt(0.048 + 0.0384146) = 1.108394·0.293963 = 0.325825.
    let (_, stderr) = study_ok(&[
        "study",
        "--vary",
        "sigma=0.25:0.35",
        "--design",
        "grid",
        "--samples",
        "5",
        "--limit",
        "18",
    ]);
    assert!(
        stderr.contains(
            "onset below 18 m/s: 2 of 5 cases, fraction 0.4000, 95 % Wilson interval [0.1176, 0.7693]"
        ),
        "{stderr}"
    );
}

#[test]
fn rank_regression_finds_the_dominant_parameter_and_its_sign() {
    // y a monotone function of x1 alone: its ranks are those of x1 (or reversed), so the
    // standardised rank regression is exactly (±1, 0) with R² = 1.
    let n = 200;
    let x1: Vec<f64> = (0..n).map(|i| ((i * 37) % n) as f64 / n as f64).collect();
    let x2: Vec<f64> = (0..n).map(|i| ((i * 91 + 13) % n) as f64).collect();
    let rising: Vec<f64> = x1.iter().map(|x| (3.0 * x).exp()).collect();
    let (beta, r2) = srrc(&[x1.clone(), x2.clone()], &rising).expect("srrc");
    assert!(
        (beta[0] - 1.0).abs() < 1e-9 && beta[1].abs() < 1e-9,
        "{beta:?}"
    );
    assert!((r2 - 1.0).abs() < 1e-9);
    let falling: Vec<f64> = x1.iter().map(|x| -x.powi(3)).collect();
    let (beta, _) = srrc(&[x2.clone(), x1.clone()], &falling).expect("srrc");
    assert!(
        beta[0].abs() < 1e-9 && (beta[1] + 1.0).abs() < 1e-9,
        "{beta:?}"
    );
    // Mostly x1, a little x2: both positive, x1 first.
    let mixed: Vec<f64> = x1
        .iter()
        .zip(&x2)
        .map(|(a, b)| 10.0 * a + 0.01 * b)
        .collect();
    let (beta, _) = srrc(&[x1, x2], &mixed).expect("srrc");
    assert!(beta[0] > 0.8 && beta[1] > 0.0 && beta[1] < 0.5, "{beta:?}");
    assert_eq!(average_ranks(&[2.0, 1.0, 2.0]), vec![2.5, 1.0, 2.5]);

    // The Somieski onset rises with sigma and does not depend on cvs (a von Schlippe
    // parameter): the study ranks sigma first, positive, and cvs near zero.
    let (_, stderr) = study_ok(&[
        "study",
        "--vary",
        "cvs=1e6:1.5e6",
        "--vary",
        "sigma=0.25:0.35",
        "--samples",
        "100",
    ]);
    let line = stderr
        .lines()
        .find(|l| l.starts_with("sensitivity"))
        .expect("sensitivity line");
    let terms = line.rsplit("): ").next().expect("terms");
    let parsed: Vec<(&str, f64)> = terms
        .split(", ")
        .map(|t| {
            let (name, v) = t.split_once(' ').expect("term");
            (name, v.parse().expect("coefficient"))
        })
        .collect();
    assert_eq!(parsed[0].0, "sigma", "{line}");
    assert!(parsed[0].1 > 0.99, "{line}");
    assert_eq!(parsed[1].0, "cvs");
    assert!(parsed[1].1.abs() < 0.05, "{line}");
}

#[test]
fn plots_are_written_for_a_two_parameter_grid() {
    let dir = scratch("plots");
    let out = dir.join("results.csv");
    let figures = dir.join("figures");
    let (code, stdout, stderr) = shimmy(&[
        "study",
        "--vary",
        "sigma=0.2:0.4:6",
        "--vary",
        "e=0.05:0.15:5",
        "--design",
        "grid",
        "--limit",
        "18",
        "--out",
        &out.to_string_lossy(),
        "--plot",
        &figures.to_string_lossy(),
    ]);
    assert_eq!(code, 0, "{stderr}");
    assert!(stdout.is_empty());
    let text = std::fs::read_to_string(&out).expect("results");
    assert_eq!(rows(&text).len(), 30);
    for name in [
        "onset_distribution.png",
        "onset_scatter.png",
        "onset_map.png",
        "sensitivity.png",
    ] {
        let bytes = std::fs::read(figures.join(name)).unwrap_or_else(|_| panic!("{name}"));
        assert!(bytes.starts_with(b"\x89PNG"), "{name}");
        assert!(stderr.contains(name), "{stderr}");
    }
}

/// Every subcommand that writes a table takes `--csv FILE`; the study's earlier `--out`
/// still works and writes the same bytes.
#[test]
fn the_table_goes_to_csv_and_out_alike() {
    let dir = scratch("csv-alias");
    let mut tables = Vec::new();
    for flag in ["--csv", "--out"] {
        let path = dir.join(format!("results{flag}.csv"));
        let (code, stdout, stderr) = shimmy(&[
            "study",
            "--vary",
            "sigma=0.25:0.35:3",
            "--design",
            "grid",
            flag,
            &path.to_string_lossy(),
        ]);
        assert_eq!(code, 0, "{flag}: {stderr}");
        assert!(stdout.is_empty(), "{flag}");
        tables.push(std::fs::read(&path).expect("table"));
    }
    assert_eq!(rows(&String::from_utf8_lossy(&tables[0])).len(), 3);
    assert_eq!(tables[0], tables[1]);
}
