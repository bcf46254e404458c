//! The profile loader under random input: the shipped profiles mutated as a fuzzer would
//! (numbers replaced by edge values, lines deleted, duplicated or swapped, keys and tokens
//! inserted) and random bytes. Loading returns a robot or an error, never panics, and every
//! robot it returns steps at mid-range with its own defaults to a finite report or an error.
//!
//! Deterministic (seeded) and bounded: `FUZZ_CASES` cases per run in CI, more with
//! `IKD_FUZZ_CASES=N cargo test -p ikd-profile --test fuzz_profile`.

use ikd_profile::Robot;
use ikd_solver::StepInput;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::path::{Path, PathBuf};

const FUZZ_CASES: usize = 1_500;

fn cases() -> usize {
    std::env::var("IKD_FUZZ_CASES")
        .ok()
        .and_then(|n| n.parse().ok())
        .unwrap_or(FUZZ_CASES)
}

fn robots() -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../robots"))
}

const NUMBERS: [&str; 16] = [
    "0",
    "-0",
    "-1",
    "1e308",
    "-1e308",
    "1.7976931348623157e308",
    "5e-324",
    "1e-300",
    "nan",
    "inf",
    "-inf",
    "0.999999",
    "1e16",
    "2",
    "100",
    "-100.5",
];

const TOKENS: [&str; 16] = [
    "\n[solver]\n",
    "\n[limits]\n",
    "\nrate_hz = 5e-324\n",
    "\nmode = \"nope\"\n",
    "\nsigma_hat = \"abs_cos joint_99\"\n",
    "\nweighted = [\"lin q base\"]\n",
    "\ntask = []\n",
    "\ntip = \"base_link\"\n",
    "\nurdf = \"/dev/zero\"\n",
    "\nurdf = \"../../../etc/passwd\"\n",
    "\"",
    "[",
    "]",
    "=",
    "\u{0}",
    "é",
];

fn mutate(lines: &mut Vec<String>, rng: &mut ChaCha8Rng) {
    if lines.is_empty() {
        lines.push(String::new());
    }
    let at = rng.random_range(0..lines.len());
    match rng.random_range(0..6) {
        // A number replaced by an edge value.
        0 | 1 => {
            let line = &lines[at];
            if let Some(start) = line.find(|c: char| c.is_ascii_digit()) {
                let end = line[start..]
                    .find(|c: char| !(c.is_ascii_digit() || c == '.' || c == 'e' || c == '-'))
                    .map_or(line.len(), |e| start + e);
                let number = NUMBERS[rng.random_range(0..NUMBERS.len())];
                lines[at] = format!("{}{number}{}", &line[..start], &line[end..]);
            }
        }
        2 => {
            lines.remove(at);
        }
        3 => {
            let line = lines[at].clone();
            lines.insert(rng.random_range(0..=lines.len()), line);
        }
        4 => {
            let other = rng.random_range(0..lines.len());
            lines.swap(at, other);
        }
        _ => {
            let token = TOKENS[rng.random_range(0..TOKENS.len())];
            let line = &mut lines[at];
            let mut cut = rng.random_range(0..=line.len());
            while !line.is_char_boundary(cut) {
                cut -= 1;
            }
            line.insert_str(cut, token);
        }
    }
}

/// Loads `text` as `dir/profile.toml` (beside a copy of its robot's URDF); a robot that loads
/// must step at the middle of its ranges to a finite report or refuse with an error.
fn exercise(dir: &Path, text: &[u8]) -> bool {
    let path = dir.join("profile.toml");
    std::fs::write(&path, text).unwrap();
    let Ok(robot) = Robot::from_profile(&path) else {
        return false;
    };
    let solver = robot.solver();
    let q: Vec<f64> = solver
        .limits()
        .joints()
        .iter()
        .map(|j| j.position.map_or(0.0, |(lo, hi)| 0.5 * (lo + hi)))
        .collect();
    let dx = vec![1e-3; solver.rows()];
    let input = StepInput {
        q: &q,
        dx: &dx,
        dt: robot.dt(),
    };
    let mut ws = solver.workspace();
    if let Ok(report) = solver.step(&mut ws, &input, robot.defaults()) {
        assert!(
            report.first_non_finite().is_none(),
            "{}: {report:?}",
            String::from_utf8_lossy(text)
        );
    }
    true
}

#[test]
fn mutated_profiles_load_or_are_refused_without_panicking() {
    let mut rng = ChaCha8Rng::seed_from_u64(0x7e57_ab1e);
    let mut seeds = Vec::new();
    let mut dirs = Vec::new();
    for name in ["tr400", "irb2000"] {
        let source = robots().join(name);
        let dir = tempfile::tempdir().unwrap();
        for entry in std::fs::read_dir(&source).unwrap() {
            let path = entry.unwrap().path();
            std::fs::copy(&path, dir.path().join(path.file_name().unwrap())).unwrap();
        }
        seeds.push(std::fs::read_to_string(source.join("profile.toml")).unwrap());
        dirs.push(dir);
    }
    let cases = cases();
    let mut loaded = 0;
    for case in 0..cases {
        let which = case % seeds.len();
        let mut lines: Vec<String> = seeds[which].lines().map(String::from).collect();
        for _ in 0..rng.random_range(1..4) {
            mutate(&mut lines, &mut rng);
        }
        loaded += exercise(dirs[which].path(), lines.join("\n").as_bytes()) as usize;
    }
    // Most single mutations hit comments or leave valid values: the robots' code is reached.
    assert!(
        loaded > cases / 8,
        "only {loaded} of {cases} mutated profiles loaded"
    );
}

#[test]
fn random_bytes_are_refused_without_panicking() {
    let mut rng = ChaCha8Rng::seed_from_u64(0xb17e_5eed);
    let dir = tempfile::tempdir().unwrap();
    for _ in 0..cases() {
        let len = rng.random_range(0..256);
        let bytes: Vec<u8> = (0..len).map(|_| rng.random()).collect();
        assert!(!exercise(dir.path(), &bytes));
    }
}
