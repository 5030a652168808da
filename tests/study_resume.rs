//! `shimmy study --csv FILE` writes its rows as the cases finish, so that a run killed
//! at any moment leaves a valid prefix of the table, and `--resume` continues such a
//! file to the bytes of an uninterrupted run. Real processes are killed (SIGKILL and
//! SIGINT) mid-run; a write error is provoked with /dev/full and with a file-size limit.

use std::os::unix::process::ExitStatusExt;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::OnceLock;
use std::time::{Duration, Instant};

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

/// A fresh scratch directory for one test.
fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("shimmy-resume-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("scratch dir");
    dir
}

fn text(p: &Path) -> &str {
    p.to_str().expect("utf-8 path")
}

/// A von Schlippe grid of 144 cases: a few seconds on two threads, tens of
/// milliseconds per case, so that a process can be stopped well inside it.
const SLOW: &[&str] = &[
    "study",
    "--tyre",
    "von-schlippe",
    "--set",
    "vonSchlippeKinematics=2",
    "--vary",
    "sigma=0.1:0.5",
    "--vary",
    "cvs=3e5:2.5e6",
    "--design",
    "grid",
    "--samples",
    "12",
    "--limit",
    "45",
];

/// A Somieski Latin hypercube of 300 cases (a fraction of a second).
const FAST: &[&str] = &[
    "study",
    "--vary",
    "sigma=0.25:0.35",
    "--vary",
    "cvs=1.0e6:1.5e6",
    "--samples",
    "300",
    "--seed",
    "1",
];

fn with(base: &[&str], more: &[&str]) -> Vec<String> {
    base.iter().chain(more).map(|s| s.to_string()).collect()
}

fn run(args: &[String]) -> (i32, String, String) {
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    shimmy(&args)
}

/// The table and the stderr lines after the first (the summaries) of an
/// uninterrupted run of `base` on two threads.
fn reference(base: &[&str], name: &str) -> (Vec<u8>, Vec<String>) {
    let dir = scratch(name);
    let file = dir.join("reference.csv");
    let (code, _, stderr) = run(&with(base, &["--threads", "2", "--csv", text(&file)]));
    assert_eq!(code, 0, "{stderr}");
    let table = std::fs::read(&file).expect("reference table");
    (table, summaries(&stderr))
}

/// The stderr lines after the first (which holds the timing).
fn summaries(stderr: &str) -> Vec<String> {
    stderr.lines().skip(1).map(String::from).collect()
}

fn slow_reference() -> &'static (Vec<u8>, Vec<String>) {
    static R: OnceLock<(Vec<u8>, Vec<String>)> = OnceLock::new();
    R.get_or_init(|| reference(SLOW, "slow-reference"))
}

fn fast_reference() -> &'static (Vec<u8>, Vec<String>) {
    static R: OnceLock<(Vec<u8>, Vec<String>)> = OnceLock::new();
    R.get_or_init(|| reference(FAST, "fast-reference"))
}

fn lines(bytes: &[u8]) -> usize {
    bytes.iter().filter(|&&b| b == b'\n').count()
}

/// `part` is the header and complete rows of `whole`: a prefix ending with a line.
fn assert_valid_prefix(part: &[u8], whole: &[u8]) {
    assert!(
        whole.starts_with(part),
        "{} bytes that are not a prefix of the uninterrupted run's table",
        part.len()
    );
    assert!(
        part.is_empty() || part.ends_with(b"\n"),
        "the file ends inside a row: {:?}",
        String::from_utf8_lossy(&part[part.len().saturating_sub(80)..])
    );
}

/// Starts the slow study writing to `file`, waits until the file holds the header and
/// at least `rows` rows, and returns the child, still running.
fn start_and_wait_for_rows(file: &Path, threads: &str, rows: usize) -> Child {
    let args = with(SLOW, &["--threads", threads, "--csv", text(file)]);
    let mut child = Command::new(env!("CARGO_BIN_EXE_shimmy"))
        .args(&args)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("spawn shimmy");
    let started = Instant::now();
    loop {
        let now = std::fs::read(file).unwrap_or_default();
        if lines(&now) > rows {
            break;
        }
        assert!(
            child.try_wait().expect("poll").is_none(),
            "the study ended before it could be interrupted"
        );
        assert!(
            started.elapsed() < Duration::from_secs(120),
            "no rows after two minutes"
        );
        std::thread::sleep(Duration::from_millis(2));
    }
    assert!(
        child.try_wait().expect("poll").is_none(),
        "the study ended before it could be interrupted"
    );
    child
}

/// Kills a run mid-way with `signal`, checks what it left, resumes it with
/// `resume_threads` threads and compares with the uninterrupted run.
fn interrupt_and_resume(name: &str, signal: &str, threads: &str, resume_threads: &str) {
    let (whole, whole_summaries) = slow_reference();
    let dir = scratch(name);
    let file = dir.join("results.csv");
    let mut child = start_and_wait_for_rows(&file, threads, 3);
    let status = if signal == "KILL" {
        child.kill().expect("SIGKILL");
        child.wait().expect("wait")
    } else {
        let pid = child.id().to_string();
        let sent = Command::new("kill")
            .args([&format!("-{signal}"), &pid])
            .status()
            .expect("run kill");
        assert!(sent.success());
        child.wait().expect("wait")
    };
    let expected = if signal == "KILL" { 9 } else { 2 };
    assert_eq!(status.signal(), Some(expected), "{status:?}");

    let left = std::fs::read(&file).expect("the interrupted table");
    assert_valid_prefix(&left, whole);
    let rows = lines(&left) - 1;
    assert!(
        rows >= 3 && left.len() < whole.len(),
        "{rows} rows left of {}",
        lines(whole) - 1
    );

    let (code, _, stderr) = run(&with(
        SLOW,
        &[
            "--threads",
            resume_threads,
            "--csv",
            text(&file),
            "--resume",
        ],
    ));
    assert_eq!(code, 0, "{stderr}");
    assert!(
        stderr.contains(&format!("{rows} cases kept from")),
        "{stderr}"
    );
    let resumed = std::fs::read(&file).expect("the resumed table");
    assert!(
        resumed == *whole,
        "the resumed table differs from the uninterrupted run's ({} against {} bytes)",
        resumed.len(),
        whole.len()
    );
    // The summaries cover every case, the kept ones included.
    assert_eq!(summaries(&stderr), *whole_summaries);
}

#[test]
fn a_study_killed_with_sigkill_leaves_a_prefix_that_resume_completes() {
    interrupt_and_resume("sigkill", "KILL", "2", "2");
}

#[test]
fn a_study_stopped_with_sigint_resumes_on_another_number_of_threads() {
    interrupt_and_resume("sigint", "INT", "2", "1");
}

#[test]
fn resume_completes_a_table_cut_at_any_byte() {
    let (whole, whole_summaries) = fast_reference();
    let header = whole.iter().position(|&b| b == b'\n').expect("header") + 1;
    let row_end = header + whole[header..].iter().position(|&b| b == b'\n').unwrap() + 1;
    let dir = scratch("cut");
    let file = dir.join("results.csv");
    let cuts = [
        0,
        1,
        header - 1,
        header,
        header + 1,
        row_end - 1,
        row_end,
        whole.len() / 2,
        whole.len() - 1,
        whole.len(),
    ];
    for cut in cuts {
        std::fs::write(&file, &whole[..cut]).expect("write the cut table");
        let (code, _, stderr) = run(&with(FAST, &["--csv", text(&file), "--resume"]));
        assert_eq!(code, 0, "cut at {cut}: {stderr}");
        let resumed = std::fs::read(&file).expect("the resumed table");
        assert!(resumed == *whole, "cut at {cut}: the resumed table differs");
        assert_eq!(summaries(&stderr), *whole_summaries, "cut at {cut}");
    }
    // A missing file starts the study anew.
    std::fs::remove_file(&file).expect("remove");
    let (code, _, stderr) = run(&with(FAST, &["--csv", text(&file), "--resume"]));
    assert_eq!(code, 0, "{stderr}");
    assert!(std::fs::read(&file).expect("the new table") == *whole);
}

#[test]
fn resume_refuses_a_file_that_is_not_this_studys_table_and_leaves_it_alone() {
    let (whole, _) = fast_reference();
    let dir = scratch("refuse");
    let file = dir.join("results.csv");
    let half = &whole[..whole.len() / 2];
    let check_refused = |content: &[u8], args: &[&str], says: &str| {
        std::fs::write(&file, content).expect("write");
        let mut all: Vec<&str> = args.to_vec();
        all.extend(["--csv", text(&file), "--resume"]);
        let (code, _, stderr) = shimmy(&all);
        assert_eq!(code, 2, "{args:?}: {stderr}");
        assert!(
            stderr.contains("cannot resume") && stderr.contains(text(&file)),
            "{stderr}"
        );
        assert!(stderr.contains(says), "{args:?}: {stderr}");
        assert!(
            std::fs::read(&file).expect("read") == content,
            "{args:?}: the refused file was changed"
        );
    };
    // Another parameter set: another header.
    let other_axes = [
        "study",
        "--vary",
        "sigma=0.25:0.35",
        "--samples",
        "300",
        "--seed",
        "1",
    ];
    check_refused(half, &other_axes, "header is not that of this study");
    // Amplitudes add columns.
    let mut amplitudes = FAST.to_vec();
    amplitudes.extend(["--amplitude-at", "30"]);
    check_refused(half, &amplitudes, "header is not that of this study");
    // The same header, another design (seed): the rows are not this study's cases.
    let mut seed = FAST.to_vec();
    *seed.last_mut().expect("the seed") = "2";
    check_refused(half, &seed, "row 1: sigma = ");
    // The same header and inputs, other options: the last kept row is computed again.
    let mut from = FAST.to_vec();
    from.extend(["--from", "2"]);
    check_refused(half, &from, "is not what this study computes for case");
    let mut set = FAST.to_vec();
    set.extend(["--set", "e=0.12"]);
    check_refused(half, &set, "is not what this study computes for case");
    // More rows than the study has cases.
    let last = whole[..whole.len() - 1]
        .iter()
        .rposition(|&b| b == b'\n')
        .expect("a row")
        + 1;
    let mut longer = whole.clone();
    longer.extend_from_slice(&whole[last..]);
    check_refused(&longer, FAST, "row 301: the study has only 300 cases");
    // Not a results table at all.
    check_refused(b"time,psi\n0,1\n", FAST, "header is not that of this study");
    // --resume needs the file.
    let mut no_file = FAST.to_vec();
    no_file.push("--resume");
    let (code, _, stderr) = shimmy(&no_file);
    assert_eq!(code, 2, "{stderr}");
}

#[test]
fn a_full_disk_stops_the_study_with_the_file_and_the_os_error() {
    let mut args = FAST.to_vec();
    args.extend(["--csv", "/dev/full"]);
    let started = Instant::now();
    let (code, stdout, stderr) = shimmy(&args);
    assert_eq!(code, 1, "{stderr}");
    assert!(stdout.is_empty());
    assert!(
        stderr.contains("cannot write /dev/full")
            && stderr.contains("No space left on device")
            && stderr.contains("stopped"),
        "{stderr}"
    );
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
    assert!(started.elapsed() < Duration::from_secs(30));
}

#[test]
fn a_file_size_limit_stops_the_study_leaving_whole_rows_that_resume_completes() {
    let (whole, whole_summaries) = fast_reference();
    let dir = scratch("efbig");
    let file = dir.join("results.csv");
    // SIGXFSZ ignored, a write past the limit fails with EFBIG; the limit (in blocks of
    // 512 or 1024 bytes, whichever the shell counts) falls inside a row.
    let command = format!(
        "trap '' XFSZ; ulimit -f 8 && exec \"$0\" \"$@\" --threads 2 --csv '{}'",
        text(&file)
    );
    let out = Command::new("sh")
        .arg("-c")
        .arg(&command)
        .arg(env!("CARGO_BIN_EXE_shimmy"))
        .args(FAST)
        .output()
        .expect("run sh");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains(&format!("cannot write {}", text(&file)))
            && stderr.contains("File too large"),
        "{stderr}"
    );
    let left = std::fs::read(&file).expect("the stopped table");
    assert!(
        left.len() <= 8 * 1024 && left.len() > 1000,
        "{} bytes",
        left.len()
    );
    assert_valid_prefix(&left, whole);
    let rows = lines(&left) - 1;
    assert!(
        stderr.contains(&format!(
            "the header and the {rows} rows written before are kept"
        )),
        "{stderr}"
    );

    let (code, _, stderr) = run(&with(FAST, &["--csv", text(&file), "--resume"]));
    assert_eq!(code, 0, "{stderr}");
    assert!(std::fs::read(&file).expect("the resumed table") == *whole);
    assert_eq!(summaries(&stderr), *whole_summaries);
}
