//! `ikd demo` with the IRB 2000 scenario over the real service: the profile's DLS takes the
//! arm into its wrist, elbow and shoulder singularities within the drives' speed limits; the
//! pseudo-inverse cannot fly the same wrist and shoulder maneuvers.

mod demo_support;

#[test]
fn irb2000_singularities_are_flown_within_the_drives_limits() {
    let (out, cases) = demo_support::demo("irb2000-singularities", "demo-irb2000");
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
