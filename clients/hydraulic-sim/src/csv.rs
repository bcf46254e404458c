//! The per-case time series as CSV (`<out>/<case>/timeseries.csv`), one row per control
//! period, with named columns so that a spreadsheet or pandas reads it without a schema.

use crate::runner::{CaseLog, StepStatus};
use crate::scenario::Scenario;
use std::fmt::Write;

/// A column name from a joint or task-component name: `lin y base` → `lin_y_base`.
fn column(prefix: &str, name: &str) -> String {
    format!("{prefix}_{}", name.replace(' ', "_"))
}

/// A number with nine decimals at most: round-off noise (1e-17) reads as 0, and the file
/// stays readable.
fn number(v: f64) -> String {
    if !v.is_finite() || v.abs() >= 1e9 {
        return v.to_string();
    }
    let text = format!("{v:.9}");
    let text = text.trim_end_matches('0').trim_end_matches('.');
    match text {
        "-0" | "" => "0".to_string(),
        t => t.to_string(),
    }
}

/// The CSV text of one case.
pub fn render(scenario: &Scenario, log: &CaseLog) -> String {
    let joints: Vec<&str> = scenario
        .robot
        .chain()
        .variables()
        .iter()
        .map(|v| v.name.as_str())
        .collect();
    let components: Vec<String> = scenario
        .robot
        .solver()
        .task()
        .components()
        .iter()
        .map(|c| c.to_string())
        .collect();
    let square = log.samples.first().is_some_and(|s| s.determinant.is_some());

    let mut header = vec!["t".to_string()];
    for prefix in ["q", "q_ref", "q_dot", "demand"] {
        header.extend(joints.iter().map(|j| column(prefix, j)));
    }
    header.extend(
        [
            "x", "y", "z", "roll", "pitch", "yaw", "x_ref", "y_ref", "z_ref",
        ]
        .map(String::from),
    );
    header.extend(components.iter().map(|c| column("err", c)));
    header.extend(["sigma_hat", "lambda"].map(String::from));
    header.extend(components.iter().map(|c| column("w", c)));
    header.extend(["in_region", "velocity_scale"].map(String::from));
    if square {
        header.push("det".into());
    }
    header.extend(["status", "limit_hits"].map(String::from));

    let mut text = header.join(",");
    text.push('\n');
    for s in &log.samples {
        let mut fields: Vec<f64> = vec![s.t];
        for series in [&s.q, &s.q_ref, &s.q_dot, &s.demand] {
            fields.extend(series);
        }
        fields.extend(s.pose.position.iter());
        fields.extend(s.pose.rpy);
        fields.extend(s.position_reference);
        fields.extend(&s.task_error);
        fields.extend([s.sigma_hat, s.lambda]);
        fields.extend(&s.weights);
        fields.extend([f64::from(u8::from(s.in_region)), s.velocity_scale]);
        fields.extend(s.determinant);
        for f in fields {
            let _ = write!(text, "{},", number(f));
        }
        let status = match s.status {
            StepStatus::Solved => "ok",
            StepStatus::Refused(_) => "refused",
            StepStatus::NonFinite => "non_finite",
        };
        let _ = writeln!(text, "{status},{}", s.limit_hits);
    }
    text
}

#[cfg(test)]
mod tests {
    use super::number;

    #[test]
    fn numbers_are_short_and_exact_enough() {
        assert_eq!(number(0.0), "0");
        assert_eq!(number(-8.7e-19), "0");
        assert_eq!(number(1.5), "1.5");
        assert_eq!(number(1.1707963267948966), "1.170796327");
        assert_eq!(number(-0.25), "-0.25");
        assert_eq!(number(f64::NAN), "NaN");
        assert_eq!(number(3.2e12), "3200000000000");
    }
}
