//! Hostile inputs to the real binary: each case is an input that once crashed ikd, hung it,
//! garbled its error or passed a non-finite number off as a result (the committed reproducers
//! are in `tests/hostile/`, the large and deep documents are generated here). Every one must
//! end within a bounded time with either a finite result or exit status 1/2 and one line on
//! stderr, free of control characters, naming the problem.

use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

fn repo() -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
}

fn hostile() -> PathBuf {
    repo().join("tests/hostile")
}

/// A process that has not ended by then has hung. Far above what any case takes (tens of
/// milliseconds; the largest documents under a second), so that a loaded 2-core machine
/// cannot make a correct case fail.
const HANG: Duration = Duration::from_secs(20);

struct Ran {
    status: ExitStatus,
    stdout: String,
    stderr: String,
}

/// Waits for `child` at most [`HANG`], killing it if it has hung.
fn finish(mut child: Child, what: &str) -> Ran {
    let start = Instant::now();
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            let mut stdout = String::new();
            let mut stderr = String::new();
            if let Some(mut out) = child.stdout.take() {
                out.read_to_string(&mut stdout).unwrap();
            }
            if let Some(mut err) = child.stderr.take() {
                err.read_to_string(&mut stderr).unwrap();
            }
            return Ran {
                status,
                stdout,
                stderr,
            };
        }
        if start.elapsed() > HANG {
            let _ = child.kill();
            panic!("{what}: still running after {HANG:?}");
        }
        std::thread::sleep(Duration::from_millis(5));
    }
}

fn ikd(args: &[&str]) -> Ran {
    let child = Command::new(env!("CARGO_BIN_EXE_ikd"))
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("ikd runs");
    // Outputs here are small: the pipes never fill while `finish` polls.
    finish(child, &format!("{args:?}"))
}

/// A refusal as the README promises it: exit status 1, nothing on stdout, one line on stderr
/// (`ikd: …`) without control characters, containing `needle`.
fn refused(args: &[&str], needle: &str) {
    let ran = ikd(args);
    assert_eq!(ran.status.code(), Some(1), "{args:?}: {}", ran.stderr);
    assert!(ran.stdout.is_empty(), "{args:?} printed {:?}", ran.stdout);
    let line = ran.stderr.strip_suffix('\n').unwrap_or(&ran.stderr);
    assert!(
        line.starts_with("ikd: ") && !line.contains('\n'),
        "{args:?}: {:?}",
        ran.stderr
    );
    assert!(
        !line.chars().any(char::is_control),
        "{args:?}: control characters in {line:?}"
    );
    assert!(line.contains(needle), "{args:?}: {line:?} lacks {needle:?}");
}

/// `ikd fk FILE` on a chain `a` → `b` at q = 0: for files that must be refused before that
/// chain is looked for.
fn fk_at(file: &str) -> [&str; 8] {
    ["fk", file, "--base", "a", "--tip", "b", "--q", "0"]
}

fn with_robots<'a>(args: &[&'a str], robots: &'a str) -> Vec<&'a str> {
    [args, &["--robots", robots]].concat()
}

fn robots() -> String {
    repo().join("robots").display().to_string()
}

/// Finite input whose arithmetic overflows f64 is refused, in every mode and over JSON
/// too, instead of printing `dq` as NaN (`null`) with exit 0. Just below the overflow the
/// step is computed and scaled to the speed limits: a finite answer, status ok.
#[test]
fn finite_input_that_overflows_is_refused_not_reported_as_nan() {
    let robots = robots();
    let q = "0,0.3,0.2,0,0.5,0";
    for dx in ["1e308,0,0,0,0,0", "1.7e308,0,0,0,0,0"] {
        for mode in [&[][..], &["--mode", "pinv"], &["--json"]] {
            let args = [&["solve", "irb2000", "--q", q, "--dx", dx][..], mode].concat();
            refused(&with_robots(&args, &robots), "dq is not finite");
        }
    }
    for dx in ["1e300,0,0,0,0,0", "5e307,5e307,5e307,5e307,5e307,5e307"] {
        let ran = ikd(&with_robots(
            &["solve", "irb2000", "--q", q, "--dx", dx, "--json"],
            &robots,
        ));
        assert!(ran.status.success(), "{dx}: {}", ran.stderr);
        let report: serde_json::Value = serde_json::from_str(&ran.stdout).unwrap();
        assert_eq!(report["scaled"], true, "{dx}");
        for key in ["dq", "achieved_dx", "task_error", "singular_values"] {
            for x in report[key].as_array().unwrap() {
                assert!(
                    x.as_f64().is_some_and(f64::is_finite),
                    "{dx}: {}",
                    ran.stdout
                );
            }
        }
    }
}

#[test]
fn a_mimic_joint_that_overflows_is_refused_by_fk_and_jacobian() {
    let urdf = hostile().join("mimic_overflow.urdf");
    let urdf = urdf.to_str().unwrap();
    let at = ["--base", "base", "--tip", "slider", "--q", "0.9"];
    for command in ["fk", "jacobian"] {
        refused(
            &[&[command, urdf][..], &at].concat(),
            "the tip pose is not finite",
        );
    }
    // Where 1e308 · q + 1e308 stays finite the pose is finite (and huge): printed.
    let ran = ikd(&[
        "fk", urdf, "--base", "base", "--tip", "slider", "--q", "-0.5", "--json",
    ]);
    assert!(ran.status.success(), "{}", ran.stderr);
}

/// `ikd … | head -1`: a reader that has gone ends ikd quietly (exit 0, nothing on stderr),
/// as for any tool writing into a pipe; the write error must not panic (exit 101).
#[test]
fn a_closed_stdout_ends_ikd_quietly() {
    let robots = robots();
    let cases: [&[&str]; 5] = [
        &["robots"],
        &["describe", "tr400"],
        &["describe", "irb2000", "--json"],
        &[
            "solve",
            "tr400",
            "--q",
            "0,-0.1,0.1,-0.1,1.1",
            "--dx",
            "0,0,0,0.001,0",
        ],
        &["fk", "irb2000", "--q", "0,0,0,0,0,0"],
    ];
    for args in cases {
        let (reader, writer) = std::io::pipe().unwrap();
        // The read end is closed before ikd writes anything: every write fails (EPIPE).
        drop(reader);
        let child = Command::new(env!("CARGO_BIN_EXE_ikd"))
            .args(with_robots(args, &robots))
            .stdin(Stdio::null())
            .stdout(writer)
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let ran = finish(child, &format!("{args:?}"));
        assert!(
            ran.status.success() && ran.stderr.is_empty(),
            "{args:?}: {:?} {:?}",
            ran.status,
            ran.stderr
        );
    }
}

/// Errors are one line, each fact once, and what they quote of the input (names, paths)
/// reaches the terminal with its control characters escaped.
#[test]
fn errors_are_one_line_with_control_characters_escaped() {
    let dir = hostile().join("robots");
    let dir = dir.to_str().unwrap();
    refused(
        &["describe", "broken-toml", "--robots", dir],
        "profile.toml: line 2, column 17 (`urdf = [unclosed`): unclosed array",
    );
    let ran = ikd(&["describe", "broken-toml", "--robots", dir]);
    assert_eq!(
        ran.stderr.matches("unclosed array").count(),
        1,
        "{}",
        ran.stderr
    );
    assert_eq!(
        ran.stderr.matches("profile.toml").count(),
        1,
        "{}",
        ran.stderr
    );

    // ESC [31m (red) and BEL in a file name.
    refused(
        &fk_at("/nowhere/\u{1b}[31mred\u{7}.urdf"),
        "\\u{1b}[31mred\\u{7}",
    );
    // A path that is not there is said to be missing, not taken for a profile name.
    refused(
        &fk_at("/nowhere/arm.urdf"),
        "cannot read URDF file /nowhere/arm.urdf: No such file",
    );
}

/// A profile is checked as it is loaded: `describe` refuses what every later `solve` would.
#[test]
fn profiles_are_checked_when_loaded() {
    let dir = hostile().join("robots");
    let dir = dir.to_str().unwrap();
    refused(
        &["describe", "tiny-rate", "--robots", dir],
        "rate_hz`: must be > 0 with a finite period 1/rate_hz, not 5e-324",
    );
    refused(
        &["describe", "urandom", "--robots", dir],
        "/dev/urandom is not a regular file",
    );
}

/// Documents built to exhaust the loader: deep nesting (once a stack overflow, SIGABRT),
/// long chains (once quadratic: seconds, then minutes), a file too large to read. Each is
/// refused or loaded, never crashes, within [`HANG`].
#[test]
fn deep_long_and_large_documents_end_with_an_answer() {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("hostile_inputs");
    std::fs::create_dir_all(&dir).unwrap();
    let write = |name: &str, text: &str| -> PathBuf {
        let path = dir.join(name);
        std::fs::write(&path, text).unwrap();
        path
    };
    let two_links = |inside: &str| {
        format!(
            "<robot name='r'><link name='a'/><link name='b'/>{inside}\
             <joint name='j' type='revolute'><parent link='a'/><child link='b'/>\
             <axis xyz='0 0 1'/><limit lower='-1' upper='1' effort='1' velocity='1'/>\
             </joint></robot>"
        )
    };
    let nested = |depth: usize| "<x>".repeat(depth) + &"</x>".repeat(depth);
    let deep = write("deep.urdf", &two_links(&nested(30_000)));
    let joint_inside = two_links("").replace(
        "<axis xyz='0 0 1'/>",
        &format!("<axis xyz='0 0 1'/>{}", nested(50_000)),
    );
    let deep_joint = write("deep_joint.urdf", &joint_inside);
    for path in [&deep, &deep_joint] {
        let ran = ikd(&[
            "fk",
            path.to_str().unwrap(),
            "--base",
            "a",
            "--tip",
            "b",
            "--q",
            "0.5",
        ]);
        assert!(
            ran.status.code() == Some(0) || ran.status.code() == Some(1),
            "{}: {:?} {}",
            path.display(),
            ran.status,
            ran.stderr
        );
    }

    let joints = 10_000;
    let mut chain = String::from("<robot name='long'><link name='l0'/>");
    for j in 1..=joints {
        chain += &format!(
            "<link name='l{j}'/><joint name='j{j}' type='revolute'><parent link='l{}'/>\
             <child link='l{j}'/><axis xyz='0 0 1'/>\
             <limit lower='-1' upper='1' effort='1' velocity='1'/></joint>",
            j - 1
        );
    }
    chain += "</robot>";
    let long = write("long.urdf", &chain);
    let q = vec!["0"; joints].join(",");
    refused(
        &[
            "fk",
            long.to_str().unwrap(),
            "--base",
            "l0",
            "--tip",
            &format!("l{joints}"),
            "--q",
            &q,
        ],
        "at most 16",
    );

    let large = dir.join("large.urdf");
    let file = std::fs::File::create(&large).unwrap();
    file.set_len(64 * 1024 * 1024 + 1).unwrap();
    refused(&fk_at(large.to_str().unwrap()), "is larger than");
    assert_no_file(Path::new("/dev/zero"));
}

/// `/dev/zero` (endless) is refused as not a file, before a byte is read.
fn assert_no_file(device: &Path) {
    refused(&fk_at(device.to_str().unwrap()), "is not a regular file");
}
