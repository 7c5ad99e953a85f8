//! Helpers shared by the filter crate's integration tests.

/// Asserts that paired runs of two precisions agree within Monte Carlo error:
/// the mean of ln η_r(narrow) − ln η_r(wide) lies within 3 standard errors of 0,
/// the runs really differ (standard error > 0), and they do not disagree far
/// more than Monte Carlo noise (standard error < 0.2).
pub fn assert_log_ratio_within_monte_carlo_error(narrow: &[f64], wide: &[f64]) {
    let d: Vec<f64> = narrow.iter().zip(wide).map(|(a, b)| a.ln() - b.ln()).collect();
    let n = d.len() as f64;
    let mean = d.iter().sum::<f64>() / n;
    let se = (d.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / (n - 1.0) / n).sqrt();
    assert!(
        se > 0.0 && mean.abs() < 3.0 * se,
        "mean log-ratio {mean}, standard error {se}"
    );
    assert!(se < 0.2, "runs disagree far more than Monte Carlo noise: se {se}");
}
