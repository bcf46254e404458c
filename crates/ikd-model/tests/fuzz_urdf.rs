//! The URDF loader under random input: random bytes, and real URDFs (the shipped robots and
//! the test fixtures) mutated as a fuzzer would — spans deleted, duplicated or moved, bytes
//! flipped, tokens that break parsers and arithmetic inserted. Whatever comes in, loading
//! returns a chain or an error, never panics, and every chain it returns evaluates (FK and
//! the Jacobian) without panicking.
//!
//! Deterministic (seeded) and bounded: `FUZZ_CASES` cases per run in CI, more with
//! `IKD_FUZZ_CASES=N cargo test -p ikd-model --test fuzz_urdf`.

use ikd_model::{ChainData, ChainSpec, Urdf};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::path::PathBuf;

const FUZZ_CASES: usize = 10_000;

fn cases() -> usize {
    std::env::var("IKD_FUZZ_CASES")
        .ok()
        .and_then(|n| n.parse().ok())
        .unwrap_or(FUZZ_CASES)
}

fn repo() -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
}

/// The seed documents: every URDF of the robots and of the test fixtures.
fn seeds() -> Vec<String> {
    let mut files = Vec::new();
    for dir in [repo().join("robots"), repo().join("tests/urdf")] {
        let mut stack = vec![dir];
        while let Some(dir) = stack.pop() {
            for entry in std::fs::read_dir(&dir).unwrap() {
                let path = entry.unwrap().path();
                if path.is_dir() {
                    stack.push(path);
                } else if path
                    .extension()
                    .is_some_and(|e| e == "urdf" || e == "xacro")
                {
                    files.push(path);
                }
            }
        }
    }
    files.sort();
    assert!(files.len() >= 10, "seed URDFs missing: {files:?}");
    files
        .iter()
        .map(|f| std::fs::read_to_string(f).unwrap())
        .collect()
}

/// Text that breaks XML, URDF or arithmetic when it lands in the wrong place.
const TOKENS: [&str; 30] = [
    "<",
    ">",
    "/>",
    "\"",
    "'",
    "&",
    "&amp;",
    "<!--",
    "-->",
    "<![CDATA[",
    "${pi}",
    "$(arg x)",
    "<xacro:include filename=\"a.xacro\"/>",
    "<xacro:macro name=\"m\">",
    "</joint>",
    "<link name=\"base_link\"/>",
    "<joint name=\"j\" type=\"revolute\">",
    "<mimic joint=\"joint_1\" multiplier=\"1e308\" offset=\"1e308\"/>",
    "<limit lower=\"1\" upper=\"-1\"/>",
    "<axis xyz=\"0 0 0\"/>",
    "<origin xyz=\"nan 0 0\" rpy=\"0 inf 0\"/>",
    "1e308",
    "-1e308",
    "NaN",
    "inf",
    "-0",
    "4.9e-324",
    "\u{0}",
    "\u{feff}",
    "é",
];

/// Numbers to put where a number was.
const NUMBERS: [&str; 14] = [
    "0",
    "-0",
    "1e308",
    "-1e308",
    "1.7976931348623157e308",
    "4.9e-324",
    "1e-300",
    "nan",
    "inf",
    "-inf",
    "3.14159",
    "1e16",
    "-1",
    "2",
];

/// Replaces the number (a run of digits, signs, dots and exponents) at or after `at`.
fn replace_number(text: &mut Vec<u8>, at: usize, rng: &mut ChaCha8Rng) {
    let is_number = |b: u8| b.is_ascii_digit() || b == b'.' || b == b'-' || b == b'e';
    let Some(start) = (at..text.len()).find(|&i| text[i].is_ascii_digit()) else {
        return;
    };
    let start = (0..start)
        .rev()
        .take_while(|&i| is_number(text[i]))
        .last()
        .unwrap_or(start);
    let end = (start..text.len())
        .find(|&i| !is_number(text[i]))
        .unwrap_or(text.len());
    let number = NUMBERS[rng.random_range(0..NUMBERS.len())].as_bytes();
    text.splice(start..end, number.iter().copied());
}

/// One mutation of `text`: half of them a number replaced (the document stays XML, and
/// the values reach the kinematics), the others structural.
fn mutate(text: &mut Vec<u8>, rng: &mut ChaCha8Rng) {
    let len = text.len().max(1);
    let at = rng.random_range(0..len.min(text.len() + 1));
    if rng.random_bool(0.5) {
        replace_number(text, at, rng);
        return;
    }
    match rng.random_range(0..6) {
        // Delete a span.
        0 => {
            let end = (at + rng.random_range(1..64)).min(text.len());
            text.drain(at..end);
        }
        // Duplicate a span in place.
        1 => {
            let end = (at + rng.random_range(1..256)).min(text.len());
            let span = text[at..end].to_vec();
            text.splice(at..at, span);
        }
        // Move a span elsewhere.
        2 => {
            let end = (at + rng.random_range(1..128)).min(text.len());
            let span: Vec<u8> = text.drain(at..end).collect();
            let to = rng.random_range(0..=text.len());
            text.splice(to..to, span);
        }
        // Flip a byte.
        3 => {
            if let Some(b) = text.get_mut(at) {
                *b ^= 1 << rng.random_range(0..8);
            }
        }
        // Insert a token.
        _ => {
            let token = TOKENS[rng.random_range(0..TOKENS.len())].as_bytes();
            text.splice(at..at, token.iter().copied());
        }
    }
}

/// Loads `text` and every chain from each root to each leaf (at most a few), and evaluates
/// each chain at zero and at a random q: whatever happens must not panic.
fn exercise(text: &str, rng: &mut ChaCha8Rng) -> (bool, usize) {
    let Ok(urdf) = Urdf::parse(text) else {
        return (false, 0);
    };
    let mut chains = 0;
    let roots: Vec<String> = urdf.roots().iter().map(|r| r.to_string()).collect();
    for root in roots.iter().take(3) {
        let Ok(leaves) = urdf.leaves_below(root) else {
            continue;
        };
        for leaf in leaves.iter().take(4) {
            let spec = ChainSpec {
                base: Some(root.clone()),
                tip: Some(leaf.to_string()),
            };
            let Ok(chain) = urdf.chain(&spec) else {
                continue;
            };
            chains += 1;
            let mut data = ChainData::new(&chain);
            let n = chain.dof();
            let mut jacobian = faer::Mat::zeros(6, n);
            for q in [
                vec![0.0; n],
                (0..n).map(|_| rng.random_range(-3.0..3.0)).collect(),
            ] {
                let _ = chain.forward_kinematics(&q, &mut data);
                chain.jacobian(&q, &mut data, jacobian.as_mut());
            }
        }
    }
    (true, chains)
}

#[test]
fn mutated_urdfs_load_or_are_refused_without_panicking() {
    let seeds = seeds();
    let mut rng = ChaCha8Rng::seed_from_u64(0x0bad_5eed);
    let (mut parsed, mut chains) = (0, 0);
    let cases = cases();
    for case in 0..cases {
        let mut text = seeds[case % seeds.len()].clone().into_bytes();
        for _ in 0..rng.random_range(1..4) {
            mutate(&mut text, &mut rng);
        }
        let text = String::from_utf8_lossy(&text);
        let (ok, found) = exercise(&text, &mut rng);
        parsed += ok as usize;
        chains += found;
    }
    // Enough documents must stay loadable (about a quarter do) for the chains' code to be
    // reached, not only the parser's refusals.
    assert!(
        parsed > cases / 8 && chains > cases / 8,
        "{parsed} of {cases} mutated documents parsed, {chains} chains"
    );
}

#[test]
fn random_bytes_are_refused_without_panicking() {
    let mut rng = ChaCha8Rng::seed_from_u64(0x5eed_b17e);
    for _ in 0..cases() {
        let len = rng.random_range(0..512);
        let mut bytes: Vec<u8> = (0..len).map(|_| rng.random()).collect();
        // Half of them start like a URDF, so that they get past the first byte.
        if rng.random_bool(0.5) {
            bytes.splice(0..0, b"<robot name='r'><link name='a'/>".iter().copied());
        }
        let _ = exercise(&String::from_utf8_lossy(&bytes), &mut rng);
    }
}
