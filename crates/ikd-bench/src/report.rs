//! The files of a run besides the plots: the JSON of everything measured, and the markdown
//! tables (printed by `ikd bench`, and written next to the JSON).

use crate::multi::MultiResult;
use crate::results::Results;
use anyhow::Context;
use std::fmt::Write;
use std::path::{Path, PathBuf};

/// Nanoseconds as microseconds with two decimals: the unit every target is stated in.
fn us(ns: u64) -> String {
    format!("{:.2}", ns as f64 / 1e3)
}

fn times(ratio: Option<f64>) -> String {
    ratio.map_or("–".into(), |r| format!("{r:.1}×"))
}

/// A cost ratio as what it adds: 1.12 → "+12 %".
fn added(ratio: Option<f64>) -> String {
    ratio.map_or("–".into(), |r| format!("{:+.0} %", 100.0 * (r - 1.0)))
}

impl Results {
    /// Every table of the run (what `ikd bench` prints, and `results.md`).
    pub fn markdown(&self) -> String {
        let mut out = String::new();
        let m = &self.machine;
        let _ = writeln!(
            out,
            "Machine: {} logical cores, {}, kernel {}, load average {:.2} at start and {:.2} at end, {} build{}; one clock read {} ns.\n",
            m.cores,
            m.cpu_model,
            m.kernel,
            m.load_average,
            self.load_average_end,
            m.build,
            if self.quick { ", quick run" } else { "" },
            m.clock_read_ns,
        );
        if !self.step.is_empty() {
            out.push_str(&step_table(self));
        }
        if let Some(why) = &self.step_corpus_skipped {
            let _ = writeln!(
                out,
                "In-process: the corpus arms were not stepped: {why}.\n"
            );
        }
        if !self.ik.rows.is_empty() || self.ik.corpus_skipped.is_some() {
            out.push_str(&ik_table(self));
        }
        let served = !self.ipc.is_empty() || !self.multi.is_empty();
        if let Some(placements) = self.methods["placement"].as_object().filter(|_| served) {
            for (label, meaning) in placements {
                let meaning = meaning.as_str().unwrap_or_default();
                let _ = writeln!(out, "Placement *{label}*: {meaning}.");
            }
            out.push('\n');
        }
        if !self.ipc.is_empty() {
            out.push_str(&ipc_table(self));
        }
        if !self.cpp.is_empty() || self.cpp_skipped.is_some() {
            out.push_str(&cpp_table(self));
        }
        if !self.multi.is_empty() || self.multi_realtime_skipped.is_some() {
            out.push_str(&multi_table(self));
        }
        if !self.python.is_empty() || self.python_skipped.is_some() {
            out.push_str(&python_table(self));
        }
        if !self.remote.rows.is_empty() || self.remote.skipped.is_some() {
            out.push_str(&remote_table(self));
        }
        out.push_str(&targets_table(self));
        out
    }
}

fn ipc_table(r: &Results) -> String {
    let mut out = String::from(
        "### IPC round trip, one client process (µs)\n\n\
         | placement | wait | pacing | p50 | p99 | p99.9 | max | solve p50 | transport p50 | transport p99 | server CPU | errors |\n\
         |---|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for i in &r.ipc {
        let _ = writeln!(
            out,
            "| {} | {} | {} | **{}** | **{}** | {} | {} | {} | {} | {} | {} | {} |",
            i.placement,
            i.wait,
            i.pacing,
            us(i.p50_ns),
            us(i.p99_ns),
            us(i.p999_ns),
            us(i.max_ns),
            us(i.solve.p50_ns),
            us(i.transport.p50_ns),
            us(i.transport.p99_ns),
            i.server_cpu
                .map_or("–".into(), |c| format!("{:.0}%", 100.0 * c)),
            i.errors,
        );
    }
    out.push('\n');
    out
}

/// The staggered levels, then the aligned burst rows and the echo server's rows, which the
/// notes under the table explain.
fn multi_table(r: &Results) -> String {
    let mut out = String::from(
        "### Many robots, one server (round trips in µs)\n\n\
         | server | placement | server polling | instances | clients | ticks | rate | achieved | deadline misses (of ticks; skipped) | p50 | p99 | p99.9 | server CPU | server RSS (peak) | flat out |\n\
         |---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    let rows = r.multi.iter().chain(&r.multi_aligned);
    let extras = r
        .multi_echo
        .iter()
        .chain(&r.multi_churn)
        .chain(&r.multi_pose);
    for m in rows.chain(extras) {
        let mut server = match (&m.attach_churn, &m.pose_load) {
            (Some(churn), _) => format!("{} + attach churn ({} cycles)", m.server, churn.cycles),
            (None, Some(pose)) => format!(
                "{} + pose solves ({} solved, {} converged, {} busy; {:.0} µs each)",
                m.server, pose.solves, pose.converged, pose.busy, pose.solve_p50_us
            ),
            (None, None) => m.server.clone(),
        };
        if !m.unreachable.is_empty() {
            let _ = write!(server, "; not measured: {}", m.unreachable.join(", "));
        }
        let _ = writeln!(
            out,
            "| {} | {} | {} / {} µs | {} | {} | {} | {} Hz | {:.1} Hz | {} of {}; {} | {} | **{}** | {} | {:.0}% | {:.1} MB ({:.1}) | {:.0} steps/s |",
            server,
            m.placement,
            m.polling.spin_us,
            m.polling.anticipate_us,
            m.instances,
            m.clients,
            m.ticks,
            m.rate_hz,
            m.achieved_hz,
            m.deadline_misses,
            m.scheduled,
            m.skipped,
            us(m.p50_ns),
            us(m.p99_ns),
            us(m.p999_ns),
            100.0 * m.server_cpu,
            m.server_rss_bytes as f64 / 1e6,
            m.server_rss_peak_bytes as f64 / 1e6,
            m.flat_out_steps_per_s,
        );
    }
    if let Some(why) = &r.multi_realtime_skipped {
        let _ = writeln!(
            out,
            "| ikd | rt-pinned | skipped: {why} |{}",
            " |".repeat(12)
        );
    }
    out.push_str("\n*server polling*: `ikd serve --spin-us` / `--anticipate-us` (µs).\n");
    if !r.multi_aligned.is_empty() {
        out.push_str(
            "\n*staggered*: the N instances tick in evenly spread slots of the period, as independent \
             controllers do (the targets are judged on these rows). *aligned*: every instance ticks at the start of the \
             period, so each period's requests arrive in one burst that one server thread answers one \
             after the other: the last waits about N solves, beyond 100 µs at 64 by construction.\n",
        );
    }
    if !r.multi_echo.is_empty() {
        out.push_str(
            "\n*echo*: the same clients and pacing against `ikd serve --echo`, which answers every \
             request ok without solving: the misses and tails of the machine and the transport. What \
             ikd adds (ikd's staggered row minus echo's):",
        );
        out.push_str(&differences(&r.multi, &r.multi_echo));
    }
    if !r.multi_churn.is_empty() {
        out.push_str(
            "\n*attach churn*: the same run while one more client connects, steps once and \
             disconnects every 100 ms, as a second client of the last instance (attaching and \
             releasing are the control thread's work). What churn adds (the churn row minus ikd's staggered \
             row):",
        );
        out.push_str(&differences(&r.multi_churn, &r.multi));
    }
    if !r.multi_pose.is_empty() {
        out.push_str(
            "\n*pose solves*: the same run while one more client asks pose solves of the last \
             instance one after the other, flat out (reachable targets, 1e-5, 5 ms budget; solved \
             on the server's pose worker at nice 19, beside the serving thread; µs each: the \
             median server time per solve). What pose solves add (the pose row minus ikd's \
             staggered row):",
        );
        out.push_str(&differences(&r.multi_pose, &r.multi));
    }
    out.push('\n');
    out
}

/// " placement ±misses, p99 ±µs;" for each row of `rows` that has a row of the same placement
/// and size in `bases` (the base subtracted), ending in a full stop.
fn differences(rows: &[MultiResult], bases: &[MultiResult]) -> String {
    let mut out = String::new();
    for row in rows {
        let base = bases
            .iter()
            .find(|b| b.placement == row.placement && b.instances == row.instances);
        if let Some(base) = base {
            let _ = write!(
                out,
                " {} {:+} misses, p99 {:+.1} µs;",
                row.placement,
                row.deadline_misses as i64 - base.deadline_misses as i64,
                (row.p99_ns as f64 - base.p99_ns as f64) / 1e3,
            );
        }
    }
    out.pop();
    out.push_str(".\n");
    out
}

/// One row per wait mode beside the Rust client's, or one saying why there are none.
fn cpp_table(r: &Results) -> String {
    let mut out = String::from(
        "### C++ client round trip beside the Rust client: one server, alternating rounds, back to back (µs)\n\n\
         | wait | C++ p50 | C++ p99 | Rust p50 | Rust p99 | C++ / Rust p50 | solve p50 | errors |\n\
         |---|---|---|---|---|---|---|---|\n",
    );
    if let Some(why) = &r.cpp_skipped {
        let _ = writeln!(out, "| skipped: {why} | | | | | | | |");
    }
    for c in &r.cpp {
        let _ = writeln!(
            out,
            "| {} | **{}** | {} | {} | {} | {} | {} | {} |",
            c.wait,
            us(c.rtt.p50_ns),
            us(c.rtt.p99_ns),
            us(c.rust.p50_ns),
            us(c.rust.p99_ns),
            c.ratio_p50.map_or("—".into(), |x| format!("{x:.3}")),
            us(c.solve.p50_ns),
            c.errors,
        );
    }
    out.push('\n');
    out
}

/// Remote rows beside the local ones, or one saying why there are none.
fn remote_table(r: &Results) -> String {
    let mut out = String::from(
        "### Remote steps over Zenoh on loopback, beside local iceoryx2 (µs)\n\n\
         | transport | pacing | clients | beside | server | p50 | p99 | max | steps/s | solve p50 | errors |\n\
         |---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    if let Some(why) = &r.remote.skipped {
        let _ = writeln!(out, "| skipped: {why} | | | | | | | | | | |");
    }
    for row in &r.remote.rows {
        let _ = writeln!(
            out,
            "| {} | {} | {} | {} | {} | **{}** | {} | {} | {:.0} | {} | {} |",
            row.transport,
            row.pacing,
            row.clients,
            row.beside,
            row.placement,
            us(row.rtt.p50_ns),
            us(row.rtt.p99_ns),
            us(row.rtt.max_ns),
            row.steps_per_s,
            us(row.solve.p50_ns),
            row.errors,
        );
    }
    out.push('\n');
    out
}

/// One row per wait mode, or one saying why the section was skipped.
fn python_table(r: &Results) -> String {
    let mut out = String::from(
        "### Python client round trip, `clients/python/examples/latency.py` (µs)\n\n\
         | wait | full `Client.step()` p50 | step p99 | raw `Client.call()` p50 | call p99 | solve p50 |\n\
         |---|---|---|---|---|---|\n",
    );
    if let Some(why) = &r.python_skipped {
        let _ = writeln!(out, "| skipped: {why} | | | | | |");
    }
    for p in &r.python {
        let _ = writeln!(
            out,
            "| {} | **{}** | **{}** | {} | {} | {} |",
            p.wait,
            us(p.step.p50_ns),
            us(p.step.p99_ns),
            us(p.call.p50_ns),
            us(p.call.p99_ns),
            us(p.solve.p50_ns),
        );
    }
    out.push('\n');
    out
}

/// A fraction as a percentage with two decimals (success rates: 99.9 % is a target).
pub(crate) fn percent(rate: f64) -> String {
    format!("{:.2} %", 100.0 * rate)
}

/// One row per robot: ikd's and the peer's success and times side by side, then the
/// answers a solver claimed but the check refused, and why rows or peer cells are missing.
fn ik_table(r: &Results) -> String {
    let mut out = String::from(
        "### Pose IK, random reachable targets (TRAC-IK's protocol; times in µs per target, failures at their full time)\n\n\
         | robot | joints | task rows | targets | ikd success | ikd mean | ikd p50 | ikd p99 | ikd iterations | ikd restarts | k success | k mean | k p50 | k p99 | k / ikd mean |\n\
         |---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    let us_f = |ns: f64| format!("{:.2}", ns / 1e3);
    for row in &r.ik.rows {
        let ikd = &row.ikd;
        let peer = match &row.peer {
            Some(p) => format!(
                "{} | {} | {} | {} | {}",
                percent(p.success_rate),
                us_f(p.time.mean_ns),
                us(p.time.p50_ns),
                us(p.time.p99_ns),
                times(row.peer_vs_ikd_mean),
            ),
            None => "n/a | | | | –".into(),
        };
        let _ = writeln!(
            out,
            "| {} | {} | {} | {} | **{}** | **{}** | {} | {} | {:.1} | {:.2} | {} |",
            row.robot,
            row.joints,
            row.task_rows,
            row.targets,
            percent(ikd.success_rate),
            us_f(ikd.time.mean_ns),
            us(ikd.time.p50_ns),
            us(ikd.time.p99_ns),
            ikd.mean_iterations.unwrap_or(0.0),
            ikd.mean_restarts,
            peer,
        );
    }
    if let Some(why) = &r.ik.corpus_skipped {
        let _ = writeln!(out, "| corpus robots skipped: {why} |{}", " |".repeat(14));
    }
    out.push('\n');
    for row in &r.ik.rows {
        let _ = write!(out, "- {}: {}", row.robot, row.source);
        let claims = std::iter::once(("ikd", &row.ikd)).chain(row.peer.as_ref().map(|p| ("k", p)));
        for (name, run) in claims {
            let _ = write!(
                out,
                "; {name} claimed {} converged, {} of them refused by the check, worst accepted errors {:.2e} m / {:.2e} rad",
                run.claimed, run.claimed_unverified, run.worst_position_error, run.worst_rotation_error,
            );
        }
        if let Some(why) = &row.peer_unavailable {
            let _ = write!(out, "; k n/a: {why}");
        }
        out.push('\n');
    }
    out.push('\n');
    out
}

fn targets_table(r: &Results) -> String {
    let mut out =
        String::from("### Targets\n\n| target | goal | this run | met |\n|---|---|---|---|\n");
    for t in &r.targets {
        let met = match t.met {
            Some(true) => "met",
            Some(false) => "**not met**",
            None => "–",
        };
        let _ = writeln!(
            out,
            "| {} | {} | {} | {} |",
            t.name, t.target, t.measured, met
        );
    }
    out.push('\n');
    out
}

/// The exact step against the peers measured in the same run and against the Cholesky floor:
/// the ratios that carry from one host to another where absolute times do not.
fn ratio_table(r: &Results) -> String {
    let mut out = String::from(
        "\n#### The step against its peers and the floor, medians of the same run\n\n\
         | robot | path | step p50 (µs) | step alone p50 / p99 (µs) | p99 / p50 alone | Cholesky floor p50 (µs) | step / floor | k p50 (µs) | k / step | KDL wdls p50 (µs) | KDL / step |\n\
         |---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    let mut missing = Vec::new();
    for s in &r.step {
        let _ = writeln!(
            out,
            "| {} | {} | {} | {} / {} | {} | {} | {} | {} | {} | {} | {} |",
            s.robot,
            s.scenario.as_str(),
            us(s.median_ns),
            us(s.step_alone.p50_ns),
            us(s.step_alone.p99_ns),
            times(s.p99_over_median),
            us(s.floor_step.p50_ns),
            times(s.step_over_floor),
            us(s.peer_median_ns),
            times(s.speedup_vs_peer),
            s.kdl_step.as_ref().map_or("–".into(), |k| us(k.p50_ns)),
            times(s.speedup_vs_kdl),
        );
        if let Some(why) = &s.kdl_missing {
            if !missing.iter().any(|(robot, _)| *robot == s.robot) {
                missing.push((s.robot.clone(), why.clone()));
            }
        }
    }
    for (robot, why) in missing {
        let _ = writeln!(out, "\nNo KDL column for {robot}: {why}.");
    }
    out
}

fn step_table(r: &Results) -> String {
    let mut out = String::from(
        "### In-process step (µs)\n\n\
         | robot | path | m×n | in region | FK+J p50 | SVD p50 | policy+δq p50 | step p50 | step p99 | step (faer SVD) p50 | step + null space p50 | null-space cost | peer step p50 | peer p99 | speed-up vs peer | J speed-up |\n\
         |---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for s in &r.step {
        let _ = writeln!(
            out,
            "| {} | {} | {} | {:.0}% | {} | {} | {} | **{}** | {} | {} | {} | {} | {} | {} | {} | {} |",
            s.robot,
            s.scenario.as_str(),
            s.shape,
            100.0 * s.in_region_fraction,
            us(s.stages.jacobian.p50_ns),
            us(s.stages.svd.p50_ns),
            us(s.stages.policy.p50_ns),
            us(s.median_ns),
            us(s.p99_ns),
            us(s.step_faer_svd.p50_ns),
            us(s.step_null_space.p50_ns),
            added(s.null_space_cost),
            us(s.peer_median_ns),
            us(s.peer_step.p99_ns),
            times(s.speedup_vs_peer),
            times(s.jacobian_speedup_vs_peer),
        );
    }
    out.push_str(&ratio_table(r));
    out.push_str("\nAgreement with the peer (untimed pass over every configuration):\n\n");
    for s in &r.step {
        let _ = writeln!(
            out,
            "- {} {}{}: max |J_ikd − J_k| = {:.1e}, max relative δq difference = {:.1e}, staged vs step δq = {:.1e}{}; warm starts {} (fallbacks {}, cold {}, {:.2} sweeps each)",
            s.robot,
            s.scenario.as_str(),
            s.sweep
                .as_ref()
                .map_or(String::new(), |w| format!(" (sweeps {} through {:.3})", w.joint, w.value)),
            s.agreement.jacobian_max_abs,
            s.agreement.dq_max_rel,
            s.agreement.staged_dq_max_abs,
            s.agreement
                .kdl_dq_max_rel_outside_region
                .map_or(String::new(), |d| format!(
                    ", KDL's δq outside the region: max relative difference {d:.1e}"
                )),
            s.warm_start.warm,
            s.warm_start.fallbacks,
            s.warm_start.cold,
            s.warm_start.mean_sweeps,
        );
    }
    out.push('\n');
    out
}

/// The JSON and markdown files of a run in `dir`.
pub fn paths(dir: &Path) -> [PathBuf; 2] {
    [dir.join("results.json"), dir.join("results.md")]
}

/// Writes the files of [`paths`] into the existing folder `dir`.
pub fn write(results: &Results, dir: &Path) -> anyhow::Result<()> {
    let [json, md] = paths(dir);
    let text = serde_json::to_string_pretty(results).context("serialising the results")?;
    std::fs::write(&json, text).with_context(|| format!("writing {}", json.display()))?;
    std::fs::write(&md, results.markdown()).with_context(|| format!("writing {}", md.display()))
}
