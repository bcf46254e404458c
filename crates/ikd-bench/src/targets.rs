//! The performance targets, each judged against a run's results: stated, measured,
//! and met or not, so a report never leaves the comparison to the reader's arithmetic.

use crate::ik::IkResult;
use crate::inproc::StepResult;
use crate::ipc::IpcResult;
use crate::multi::MultiResult;
use crate::remote::RemoteSection;
use crate::report::percent;
use crate::trajectory::Scenario;
use serde::Serialize;

#[derive(Debug, Clone, Serialize)]
pub struct Target {
    pub name: String,
    pub target: String,
    pub measured: String,
    /// `None` when this run did not measure it.
    pub met: Option<bool>,
}

fn target(name: &str, target: &str, measured: Option<(String, bool)>) -> Target {
    Target {
        name: name.into(),
        target: target.into(),
        measured: measured
            .as_ref()
            .map_or("not measured".into(), |m| m.0.clone()),
        met: measured.map(|m| m.1),
    }
}

fn us(ns: u64) -> String {
    format!("{:.2} µs", ns as f64 / 1e3)
}

/// The rows the step targets are judged on: the smooth path of the IRB 2000 and of every
/// arm from the real-robot corpus measured (the realistic workload).
fn path_rows(step: &[StepResult]) -> Vec<&StepResult> {
    step.iter()
        .filter(|s| s.scenario == Scenario::Path && (s.robot == "irb2000" || s.corpus))
        .collect()
}

/// The worst of `rows` by `ratio` (the least, for a target that wants more; `higher` false
/// for one that wants less), as "value (robot)", and whether every row meets `limit`. `None`
/// when no row has the ratio.
fn worst_ratio(
    rows: &[&StepResult],
    ratio: impl Fn(&StepResult) -> Option<f64>,
    higher: bool,
    limit: f64,
) -> Option<(String, bool)> {
    let measured: Vec<(f64, &str)> = rows
        .iter()
        .filter_map(|s| ratio(s).map(|r| (r, s.robot.as_str())))
        .collect();
    let worst = measured.iter().min_by(|a, b| match higher {
        true => a.0.total_cmp(&b.0),
        false => b.0.total_cmp(&a.0),
    })?;
    let all = measured
        .iter()
        .all(|(r, _)| if higher { *r >= limit } else { *r <= limit });
    let missing = rows.len() - measured.len();
    let note = match missing {
        0 => String::new(),
        n => format!("; {n} robot(s) not measured"),
    };
    Some((
        format!("{:.2}× ({}){note}", worst.0, worst.1),
        all && missing == 0,
    ))
}

/// The row of `rows` with the least `key` (the worst, for a target that wants more), as
/// "value (robot)", and whether every row meets `meets`.
fn worst_of(
    rows: &[&IkResult],
    key: impl Fn(&IkResult) -> f64,
    show: impl Fn(f64) -> String,
    meets: impl Fn(f64) -> bool,
) -> Option<(String, bool)> {
    let worst = rows.iter().min_by(|a, b| key(a).total_cmp(&key(b)))?;
    let all = rows.iter().all(|r| meets(key(r)));
    Some((format!("{} ({})", show(key(worst)), worst.robot), all))
}

/// The IK targets over the robots measured, each judged on its worst robot.
fn ik_targets(ik: &[IkResult]) -> Vec<Target> {
    let all: Vec<&IkResult> = ik.iter().collect();
    let with_peer: Vec<&IkResult> = ik.iter().filter(|r| r.peer.is_some()).collect();
    // Keyed negated where less is better, so that the minimum is the worst.
    let mean_us = |r: &IkResult| -r.ikd.time.mean_ns / 1e3;
    let median_us = |r: &IkResult| -(r.ikd.time.p50_ns as f64) / 1e3;
    let vs_peer = worst_of(
        &with_peer,
        |r| r.peer_vs_ikd_mean.unwrap_or(0.0),
        |x| format!("{x:.1}×"),
        |x| x >= 10.0,
    )
    .map(|(shown, faster)| {
        // Higher success wherever the peer misses a target; where both reach every target
        // neither can be higher, and the tie at the ceiling is named instead.
        let peer_successes = |r: &IkResult| r.peer.as_ref().map_or(0, |p| p.successes);
        let both_complete =
            |r: &IkResult| r.ikd.successes == r.targets && peer_successes(r) == r.targets;
        let names = |rows: Vec<&&IkResult>| -> String {
            rows.iter()
                .map(|r| r.robot.as_str())
                .collect::<Vec<_>>()
                .join(", ")
        };
        let not_higher: Vec<&&IkResult> = with_peer
            .iter()
            .filter(|r| peer_successes(r) >= r.ikd.successes && !both_complete(r))
            .collect();
        let complete: Vec<&&IkResult> = with_peer.iter().filter(|r| both_complete(r)).collect();
        let mut shown = shown;
        if !complete.is_empty() {
            shown = format!("{shown}; both solved every target on {}", names(complete));
        }
        match not_higher.is_empty() {
            true => (shown, faster),
            false => (
                format!("{shown}; success not higher on {}", names(not_higher)),
                false,
            ),
        }
    });
    vec![
        target(
            "IK success, every robot",
            "≥ 99.9 %",
            worst_of(&all, |r| r.ikd.success_rate, percent, |x| x >= 0.999),
        ),
        target(
            "IK mean time vs peer (k), at a higher success rate (or both at 100 %), every robot",
            "≥ 10× lower",
            vs_peer,
        ),
        target(
            "IK mean time per target, every robot",
            "≤ 40 µs",
            worst_of(&all, mean_us, |x| format!("{:.1} µs", -x), |x| -x <= 40.0),
        ),
        target(
            "IK median time per target, every robot",
            "≤ 15 µs",
            worst_of(&all, median_us, |x| format!("{:.1} µs", -x), |x| -x <= 15.0),
        ),
    ]
}

/// Every target, the IPC and many-robot ones once per placement measured.
pub fn evaluate(
    step: &[StepResult],
    ipc: &[IpcResult],
    multi: &[MultiResult],
    ik: &[IkResult],
    remote: &RemoteSection,
) -> Vec<Target> {
    let rows = path_rows(step);
    let mut targets = vec![
        target(
            "Exact step vs KDL's ChainIkSolverVel_wdls, medians, along paths",
            "≥ 5× faster",
            worst_ratio(&rows, |s| s.speedup_vs_kdl, true, 5.0),
        ),
        target(
            "Exact step vs the k peer, medians, along paths",
            "≥ 5× faster",
            worst_ratio(&rows, |s| s.speedup_vs_peer, true, 5.0),
        ),
        target(
            "Exact step vs the Cholesky floor step, medians, along paths",
            "≤ 5×",
            worst_ratio(&rows, |s| s.step_over_floor, false, 5.0),
        ),
        target(
            "Exact step p99 / median, alone along paths",
            "≤ 1.6×",
            worst_ratio(&rows, |s| s.p99_over_median, false, 1.6),
        ),
    ];
    let hybrid = ipc
        .iter()
        .filter(|r| r.wait.starts_with("hybrid") && r.pacing == "back-to-back");
    for r in hybrid {
        targets.push(target(
            &format!("IPC hybrid round trip, p50 ({})", r.placement),
            "≤ 4 µs",
            Some((us(r.p50_ns), r.p50_ns <= 4_000)),
        ));
        targets.push(target(
            &format!("IPC hybrid round trip, p99 ({})", r.placement),
            "≤ 25 µs",
            Some((us(r.p99_ns), r.p99_ns <= 25_000)),
        ));
    }
    for m in multi.iter().filter(|m| m.instances == 64) {
        let mb = m.server_rss_peak_bytes as f64 / 1e6;
        targets.extend([
            target(
                &format!(
                    "64 instances at 1 kHz, staggered ticks: deadline misses ({})",
                    m.placement
                ),
                "0",
                Some((
                    m.deadline_misses.to_string(),
                    m.deadline_misses == 0 && m.errors == 0,
                )),
            ),
            target(
                &format!(
                    "64 instances at 1 kHz, staggered ticks: round trip p99 ({})",
                    m.placement
                ),
                "≤ 100 µs",
                Some((us(m.p99_ns), m.p99_ns <= 100_000)),
            ),
            target(
                &format!("64 instances: server RSS ({})", m.placement),
                "≤ 30 MB",
                Some((format!("{mb:.1} MB (peak)"), mb <= 30.0)),
            ),
        ]);
    }
    if ipc.is_empty() {
        targets.push(target(
            "IPC hybrid round trip",
            "p50 ≤ 4 µs, p99 ≤ 25 µs",
            None,
        ));
    }
    if multi.is_empty() {
        targets.push(target(
            "64 instances at 1 kHz",
            "no misses, p99 ≤ 100 µs, RSS ≤ 30 MB",
            None,
        ));
    }
    targets.extend(ik_targets(ik));
    targets.extend(remote_targets(remote));
    targets
}

/// The remote round trip over loopback, and the local round trip's exposure to remote load.
fn remote_targets(remote: &RemoteSection) -> Vec<Target> {
    let zenoh = remote
        .rows
        .iter()
        .find(|r| r.transport == "zenoh (loopback)" && r.pacing == "back-to-back");
    let echo = remote
        .rows
        .iter()
        .find(|r| r.transport.starts_with("zenoh echo"));
    let paced = |placement: &str, beside: &str| {
        remote.rows.iter().find(|r| {
            r.transport.starts_with("iceoryx2")
                && r.pacing != "back-to-back"
                && r.placement == placement
                && r.beside == beside
        })
    };
    let exposure = |placement: &str| {
        let alone = paced(placement, "alone")?;
        let loaded = paced(placement, "a remote client flat out")?;
        let ratio = loaded.rtt.p99_ns as f64 / alone.rtt.p99_ns.max(1) as f64;
        Some((
            format!(
                "{} → {} ({ratio:.2}×)",
                us(alone.rtt.p99_ns),
                us(loaded.rtt.p99_ns)
            ),
            ratio <= 1.5,
        ))
    };
    vec![
        target(
            "Remote step round trip over Zenoh on loopback, p50",
            "≤ 150 µs",
            zenoh.map(|r| {
                let floor = echo.map_or(String::new(), |e| {
                    let ratio = r.rtt.p50_ns as f64 / e.rtt.p50_ns.max(1) as f64;
                    format!("; Zenoh's own echo {}, {ratio:.2}×", us(e.rtt.p50_ns))
                });
                (
                    format!("{}{floor}", us(r.rtt.p50_ns)),
                    r.rtt.p50_ns <= 150_000,
                )
            }),
        ),
        target(
            "Local 1 kHz round trip p99, alone → beside a remote client flat out (shared)",
            "≤ 1.5× (noise)",
            exposure("shared"),
        ),
        target(
            "Local 1 kHz round trip p99, alone → beside a remote client flat out (rt-pinned)",
            "≤ 1.5× (noise)",
            exposure("rt-pinned"),
        ),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ik::SolverRun;
    use crate::stats::Summary;

    fn run(successes: usize, mean_us: f64) -> SolverRun {
        SolverRun {
            successes,
            success_rate: successes as f64 / 100.0,
            claimed: successes,
            claimed_unverified: 0,
            time: Summary {
                mean_ns: mean_us * 1e3,
                ..Summary::default()
            },
            mean_iterations: None,
            mean_restarts: 0.0,
            worst_position_error: 0.0,
            worst_rotation_error: 0.0,
        }
    }

    fn row(robot: &str, ikd: usize, peer: usize) -> IkResult {
        IkResult {
            robot: robot.into(),
            source: String::new(),
            joints: 6,
            task_rows: 6,
            targets: 100,
            ikd: run(ikd, 10.0),
            peer: Some(run(peer, 150.0)),
            peer_unavailable: None,
            peer_vs_ikd_mean: Some(15.0),
        }
    }

    fn vs_peer(rows: &[IkResult]) -> Target {
        ik_targets(rows).swap_remove(1)
    }

    #[test]
    fn the_speed_target_needs_higher_success_unless_both_solve_every_target() {
        let met = vs_peer(&[row("a", 100, 99), row("b", 100, 100)]);
        assert_eq!(met.met, Some(true), "{}", met.measured);
        assert!(met.measured.contains("both solved every target on b"));
        for (ikd, peer) in [(99, 99), (98, 99)] {
            let missed = vs_peer(&[row("a", 100, 99), row("c", ikd, peer)]);
            assert_eq!(missed.met, Some(false), "{}", missed.measured);
            assert!(missed.measured.contains("success not higher on c"));
        }
    }
}
