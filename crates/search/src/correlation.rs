//! Rank correlations between η and another measure over a set of candidates,
//! with percentile-bootstrap confidence intervals.

use netobs_dynamics::stream::{Purpose, stream};
use rand::RngExt;

/// Spearman's ρ and Kendall's τ_b with 95% bootstrap intervals.
#[derive(Debug, Clone, PartialEq)]
pub struct RankCorrelation {
    /// Pairs used (candidates where both values exist).
    pub n: usize,
    pub spearman: f64,
    pub spearman_ci: (f64, f64),
    pub kendall: f64,
    pub kendall_ci: (f64, f64),
}

/// Mid-ranks (ties share the average rank), 1-based.
pub fn ranks(values: &[f64]) -> Vec<f64> {
    let mut order: Vec<usize> = (0..values.len()).collect();
    order.sort_by(|&a, &b| values[a].total_cmp(&values[b]));
    let mut r = vec![0.0; values.len()];
    let mut i = 0;
    while i < order.len() {
        let mut j = i;
        while j + 1 < order.len() && values[order[j + 1]] == values[order[i]] {
            j += 1;
        }
        let mid = (i + j) as f64 / 2.0 + 1.0;
        for &o in &order[i..=j] {
            r[o] = mid;
        }
        i = j + 1;
    }
    r
}

fn pearson(a: &[f64], b: &[f64]) -> Option<f64> {
    let n = a.len() as f64;
    let ma = a.iter().sum::<f64>() / n;
    let mb = b.iter().sum::<f64>() / n;
    let (mut sab, mut saa, mut sbb) = (0.0, 0.0, 0.0);
    for (x, y) in a.iter().zip(b) {
        sab += (x - ma) * (y - mb);
        saa += (x - ma) * (x - ma);
        sbb += (y - mb) * (y - mb);
    }
    (saa > 0.0 && sbb > 0.0).then(|| sab / (saa * sbb).sqrt())
}

/// Spearman's ρ: the Pearson correlation of the mid-ranks; `None` if either is constant.
pub fn spearman(a: &[f64], b: &[f64]) -> Option<f64> {
    pearson(&ranks(a), &ranks(b))
}

/// Kendall's τ_b = (C − D) / sqrt((n₀ − n₁)(n₀ − n₂)), ties in either variable
/// accounted for; `None` if either is constant.
pub fn kendall(a: &[f64], b: &[f64]) -> Option<f64> {
    let n = a.len();
    let (mut concordant, mut discordant, mut ties_a, mut ties_b) = (0i64, 0i64, 0i64, 0i64);
    for i in 0..n {
        for j in i + 1..n {
            let da = (a[i] - a[j]).partial_cmp(&0.0)? as i64;
            let db = (b[i] - b[j]).partial_cmp(&0.0)? as i64;
            match (da, db) {
                (0, 0) => {
                    ties_a += 1;
                    ties_b += 1;
                }
                (0, _) => ties_a += 1,
                (_, 0) => ties_b += 1,
                _ if da == db => concordant += 1,
                _ => discordant += 1,
            }
        }
    }
    let pairs = (n * (n.saturating_sub(1)) / 2) as i64;
    let denom = (((pairs - ties_a) * (pairs - ties_b)) as f64).sqrt();
    (denom > 0.0).then(|| (concordant - discordant) as f64 / denom)
}

/// The partial Spearman correlation of a and b given c: the Pearson
/// correlation of their mid-ranks once each is regressed on c's,
/// (ρ_ab − ρ_ac·ρ_bc) / √((1 − ρ_ac²)(1 − ρ_bc²)). It asks whether b explains
/// anything about a that c does not. `None` when a variable is constant or b or
/// a is a function of c's ranks.
pub fn partial_spearman(a: &[f64], b: &[f64], c: &[f64]) -> Option<f64> {
    let (ab, ac, bc) = (spearman(a, b)?, spearman(a, c)?, spearman(b, c)?);
    let denominator = ((1.0 - ac * ac) * (1.0 - bc * bc)).sqrt();
    (denominator > 1e-12).then(|| ((ab - ac * bc) / denominator).clamp(-1.0, 1.0))
}

/// A statistic's values over independent draws, summarised.
#[derive(Debug, Clone, PartialEq)]
pub struct DrawSummary {
    /// Draws where the statistic is defined.
    pub n: usize,
    pub mean: f64,
    /// 95 % percentile-bootstrap interval of the mean (draws resampled).
    pub mean_ci: (f64, f64),
    pub median: f64,
    pub q1: f64,
    pub q3: f64,
    /// Draws where it is above zero.
    pub positive: usize,
}

/// The mean of `values` over draws with `resamples` bootstrap replicates from
/// stream (seed, Bootstrap, salt); `None` without values.
pub fn summarize_draws(values: &[f64], resamples: usize, seed: u64, salt: u64) -> Option<DrawSummary> {
    let n = values.len();
    if n == 0 {
        return None;
    }
    let mean = |v: &mut dyn Iterator<Item = f64>| v.sum::<f64>() / n as f64;
    let mut rng = stream(seed, Purpose::Bootstrap, &[salt]);
    let mut means: Vec<f64> = (0..resamples)
        .map(|_| mean(&mut (0..n).map(|_| values[rng.random_range(0..n)])))
        .collect();
    means.sort_by(f64::total_cmp);
    let mut sorted = values.to_vec();
    sorted.sort_by(f64::total_cmp);
    let point = mean(&mut values.iter().copied());
    Some(DrawSummary {
        n,
        mean: point,
        mean_ci: if means.is_empty() {
            (point, point)
        } else {
            (
                netobs_filter::quantile_sorted(&means, 0.025),
                netobs_filter::quantile_sorted(&means, 0.975),
            )
        },
        median: netobs_filter::quantile_sorted(&sorted, 0.5),
        q1: netobs_filter::quantile_sorted(&sorted, 0.25),
        q3: netobs_filter::quantile_sorted(&sorted, 0.75),
        positive: values.iter().filter(|&&v| v > 0.0).count(),
    })
}

/// ρ and τ of the pairs where both values exist, with `resamples` bootstrap
/// replicates (pairs drawn with replacement from stream (seed, Bootstrap, salt)).
/// `None` with fewer than 3 pairs or a constant variable.
pub fn rank_correlation(pairs: &[(f64, f64)], resamples: usize, seed: u64, salt: u64) -> Option<RankCorrelation> {
    if pairs.len() < 3 {
        return None;
    }
    let (a, b): (Vec<f64>, Vec<f64>) = pairs.iter().copied().unzip();
    let rho = spearman(&a, &b)?;
    let tau = kendall(&a, &b)?;
    let mut rng = stream(seed, Purpose::Bootstrap, &[salt]);
    let (mut rhos, mut taus) = (Vec::with_capacity(resamples), Vec::with_capacity(resamples));
    let (mut ra, mut rb) = (vec![0.0; a.len()], vec![0.0; a.len()]);
    for _ in 0..resamples {
        for k in 0..a.len() {
            let i = rng.random_range(0..a.len());
            ra[k] = a[i];
            rb[k] = b[i];
        }
        // A replicate that drew a constant sample carries no rank information.
        if let (Some(r), Some(t)) = (spearman(&ra, &rb), kendall(&ra, &rb)) {
            rhos.push(r);
            taus.push(t);
        }
    }
    let interval = |v: &mut Vec<f64>, point: f64| {
        if v.is_empty() {
            return (point, point);
        }
        v.sort_by(f64::total_cmp);
        (
            netobs_filter::quantile_sorted(v, 0.025),
            netobs_filter::quantile_sorted(v, 0.975),
        )
    };
    Some(RankCorrelation {
        n: pairs.len(),
        spearman: rho,
        spearman_ci: interval(&mut rhos, rho),
        kendall: tau,
        kendall_ci: interval(&mut taus, tau),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mid_ranks_share_ties() {
        assert_eq!(ranks(&[10.0, 30.0, 20.0, 30.0]), vec![1.0, 3.5, 2.0, 3.5]);
    }

    #[test]
    fn perfect_and_reversed_orders() {
        let a = [1.0, 2.0, 3.0, 4.0, 5.0];
        let up = [2.0, 4.0, 8.0, 16.0, 32.0];
        let down: Vec<f64> = up.iter().map(|v| -v).collect();
        assert_eq!(spearman(&a, &up), Some(1.0));
        assert_eq!(kendall(&a, &up), Some(1.0));
        assert_eq!(spearman(&a, &down), Some(-1.0));
        assert_eq!(kendall(&a, &down), Some(-1.0));
        assert_eq!(spearman(&a, &[1.0; 5]), None);
    }

    #[test]
    fn known_values_with_ties() {
        // By hand: C = 6, D = 3, one tie in b of 10 pairs: τ_b = 3/√90.
        // Mid-ranks of b are (4, 1, 2.5, 2.5, 5): ρ = 3.5/√95.
        let a = [1.0, 2.0, 3.0, 4.0, 5.0];
        let b = [3.0, 1.0, 2.0, 2.0, 5.0];
        assert!((kendall(&a, &b).unwrap() - 3.0 / 90f64.sqrt()).abs() < 1e-12);
        assert!((spearman(&a, &b).unwrap() - 3.5 / 95f64.sqrt()).abs() < 1e-12);
    }

    /// The partial correlation is the correlation of the rank residuals after
    /// a least-squares fit on the conditioning ranks.
    #[test]
    fn partial_spearman_is_the_correlation_of_rank_residuals() {
        let c: Vec<f64> = (0..30).map(|i| i as f64).collect();
        let b: Vec<f64> = (0..30).map(|i| ((i * 17) % 30) as f64 + 0.3 * i as f64).collect();
        let a: Vec<f64> = (0..30).map(|i| c[i] + 0.5 * b[i] + ((i * 7) % 5) as f64).collect();
        let residuals = |x: &[f64]| {
            let (rx, rc) = (ranks(x), ranks(&c));
            let (mx, mc) = (rx.iter().sum::<f64>() / 30.0, rc.iter().sum::<f64>() / 30.0);
            let slope = rx.iter().zip(&rc).map(|(x, c)| (x - mx) * (c - mc)).sum::<f64>()
                / rc.iter().map(|c| (c - mc) * (c - mc)).sum::<f64>();
            rx.iter()
                .zip(&rc)
                .map(|(x, c)| x - mx - slope * (c - mc))
                .collect::<Vec<f64>>()
        };
        let expected = pearson(&residuals(&a), &residuals(&b)).unwrap();
        let partial = partial_spearman(&a, &b, &c).unwrap();
        assert!((partial - expected).abs() < 1e-12, "{partial} vs {expected}");
        assert!(partial > 0.3, "b explains a beyond c: {partial}");
        assert_eq!(partial_spearman(&a, &c, &c), None, "c given c explains nothing new");
    }

    #[test]
    fn draw_summaries_bracket_the_mean_and_count_the_signs() {
        let values = [0.5, 0.6, 0.4, 0.55, -0.1, 0.7, 0.45, 0.5];
        let s = summarize_draws(&values, 2000, 3, 1).unwrap();
        assert_eq!((s.n, s.positive), (8, 7));
        assert!((s.mean - 0.45).abs() < 1e-12);
        assert!(s.mean_ci.0 < s.mean && s.mean < s.mean_ci.1 && s.mean_ci.1 - s.mean_ci.0 < 0.4);
        assert_eq!(s.median, 0.5);
        assert_eq!(summarize_draws(&[], 100, 3, 1), None);
    }

    #[test]
    fn bootstrap_interval_brackets_the_estimate_and_is_reproducible() {
        let pairs: Vec<(f64, f64)> = (0..40)
            .map(|i| (i as f64, (i as f64 * 0.7).sin() + i as f64 / 10.0))
            .collect();
        let c = rank_correlation(&pairs, 500, 1, 0).unwrap();
        assert!(c.spearman_ci.0 <= c.spearman && c.spearman <= c.spearman_ci.1);
        assert!(c.kendall_ci.0 <= c.kendall && c.kendall <= c.kendall_ci.1);
        assert!(c.spearman_ci.1 - c.spearman_ci.0 > 0.01);
        assert_eq!(rank_correlation(&pairs, 500, 1, 0), Some(c));
        assert_eq!(rank_correlation(&pairs[..2], 500, 1, 0), None);
    }
}
