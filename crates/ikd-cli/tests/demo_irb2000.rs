//! `ikd demo` with the IRB 2000 scenario over the real service: the profile's DLS takes the
//! arm into its wrist, elbow and shoulder singularities within the drives' speed limits; the
//! pseudo-inverse cannot fly the same wrist and shoulder maneuvers.

use ikd_hydraulic_sim::Summary;
use std::path::PathBuf;
use std::process::Command;

#[test]
fn irb2000_singularities_are_flown_within_the_drives_limits() {
    let out = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("demo-irb2000");
    let _ = std::fs::remove_dir_all(&out);
    let run = Command::new(env!("CARGO_BIN_EXE_ikd"))
        .args([
            "--json",
            "demo",
            "--scenario",
            "irb2000-singularities",
            "--out",
        ])
        .arg(&out)
        .arg("--robots")
        .arg(concat!(env!("CARGO_MANIFEST_DIR"), "/../../robots"))
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&run.stdout).unwrap();
    let cases: Vec<Summary> = serde_json::from_value(v["cases"].clone()).unwrap();
    let find = |name: &str| cases.iter().find(|s| s.case == name).unwrap();
    for case in ["wrist", "elbow", "shoulder"] {
        let s = find(case);
        assert!(!s.broke_down, "{case}: {:?}", s.breakdown);
        assert!(
            s.max_demand_ratio < 1.0,
            "{case}: demand/limit {}",
            s.max_demand_ratio
        );
        let sigma = s.min_sigma_hat.unwrap();
        assert!(sigma < 5e-4, "{case}: min σ̂ {sigma}");
    }
    assert_eq!(find("wrist").singularity_crossings, Some(1));
    assert_eq!(find("shoulder").singularity_crossings, Some(1));
    for case in ["wrist-pinv", "shoulder-pinv"] {
        assert!(find(case).broke_down, "{case}");
    }
    assert!(out.join("report.md").is_file() && out.join("fig3_joint.svg").is_file());
}
