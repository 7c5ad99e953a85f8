//! SVG figures (plotters, SVG backend): pure functions that return the SVG
//! document as a `String`; the caller writes the files.
//!
//! Text is written as SVG `<text>` elements (no system fonts needed); plotters
//! only estimates text extents for the layout. Degenerate input never panics:
//! empty input gives a "no data" figure, non-finite values are skipped,
//! constant values get a padded axis range and a log scale falls back to a
//! linear one when a value is not positive.

use plotters::chart::MeshStyle;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use crate::error::Result;

mod boxplot;
mod count;
mod ranked;
mod scatter;
mod statistics;

pub use boxplot::{NodeBox, node_boxplot};
pub use count::{CountPoint, eta_vs_count};
pub use ranked::{RankedPoint, ranked_sets};
pub use scatter::scatter;
pub use statistics::{DrawSeries, draw_statistics};

const WIDTH: u32 = 900;
const HEIGHT: u32 = 600;
const BOX_HEIGHT: u32 = 700;
const FONT: &str = "sans-serif";
/// Font sizes (plotters' SVG backend writes them ÷ 1.24).
const CAPTION: u32 = 26;
const AXIS: u32 = 19;
const LABEL: u32 = 16;
const ETA_LABEL: &str = "η (normalised RMSE)";

/// Series colours (Tableau 10: distinguishable, print-friendly).
const COLOURS: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
];
const OTHER_NODE: RGBColor = RGBColor(158, 202, 225);
const SENSOR_NODE: RGBColor = RGBColor(253, 141, 60);

/// Every figure's mesh: axis descriptions and labels in [`FONT`], faint major
/// grid lines, no minor ones.
trait HouseStyle {
    fn house_style(&mut self) -> &mut Self;
}

impl<X: Ranged, Y: Ranged, DB: DrawingBackend> HouseStyle for MeshStyle<'_, '_, X, Y, DB> {
    fn house_style(&mut self) -> &mut Self {
        self.axis_desc_style((FONT, AXIS))
            .label_style((FONT, LABEL))
            .bold_line_style(BLACK.mix(0.12))
            .light_line_style(TRANSPARENT)
    }
}

type Area<'a> = DrawingArea<SVGBackend<'a>, Shift>;

/// Ticks 1-2-5 (or 1..9, or powers of ten) × 10^k inside `lo..hi`, at least about four of them.
fn log_ticks(lo: f64, hi: f64) -> Vec<f64> {
    let (k0, k1) = (lo.log10().floor() as i32, hi.log10().ceil() as i32);
    let candidates: [&[f64]; 3] = [&[1.0], &[1.0, 2.0, 5.0], &[1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0]];
    let mut ticks = Vec::new();
    for mantissas in candidates {
        ticks = (k0..=k1)
            .flat_map(|k| mantissas.iter().map(move |m| m * 10f64.powi(k)))
            .filter(|v| *v >= lo && *v <= hi)
            .collect();
        if ticks.len() >= 4 {
            break;
        }
    }
    if ticks.len() > 12 {
        let step = ticks.len().div_ceil(10);
        ticks = ticks.into_iter().step_by(step).collect();
    }
    ticks
}

fn legend<'a, X, Y>(
    chart: &mut ChartContext<'a, SVGBackend<'a>, Cartesian2d<X, Y>>,
    position: SeriesLabelPosition,
) -> Result<()>
where
    X: Ranged,
    Y: Ranged,
{
    chart
        .configure_series_labels()
        .position(position)
        .margin(10)
        .label_font((FONT, LABEL))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK.mix(0.4))
        .draw()?;
    Ok(())
}

/// The title font size, smaller for long titles so they fit the 900 px width.
fn caption_size(title: &str) -> u32 {
    let chars = title.chars().count().max(1) as f64;
    (2150.0 / chars).clamp(14.0, CAPTION as f64) as u32
}

/// A figure with the title and "no data".
fn no_data(title: &str, width: u32, height: u32) -> Result<String> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (width, height)).into_drawing_area();
        root.fill(&WHITE)?;
        let root = root.margin(8, 0, 0, 0).titled(title, (FONT, caption_size(title)))?;
        let (w, h) = root.dim_in_pixel();
        let grey = BLACK.mix(0.6);
        let style = TextStyle::from((FONT, 20).into_font())
            .color(&grey)
            .pos(Pos::new(HPos::Center, VPos::Center));
        root.draw(&Text::new("no data", (w as i32 / 2, h as i32 / 2), style))?;
        root.present()?;
    }
    Ok(svg)
}

/// The finite range of `values`, padded by 5% (constant values: ±10% of the value, or ±1 at 0).
fn padded_range(values: impl IntoIterator<Item = f64>) -> Option<(f64, f64)> {
    let (lo, hi) = finite_min_max(values)?;
    let scale = lo.abs().max(hi.abs());
    let span = hi - lo;
    let pad = if span > 1e-12 * scale && span.is_finite() {
        0.05 * span
    } else if scale > 0.0 {
        0.1 * scale
    } else {
        1.0
    };
    let (a, b) = (lo - pad, hi + pad);
    if a.is_finite() && b.is_finite() && a < b {
        Some((a, b))
    } else {
        Some((-1.0, 1.0))
    }
}

/// The range of positive finite `values` for a log axis, padded multiplicatively.
fn log_range(values: impl IntoIterator<Item = f64>) -> Option<(f64, f64)> {
    let (lo, hi) = finite_min_max(values.into_iter().filter(|v| *v > 0.0))?;
    let (a, b) = if hi / lo < 1.0 + 1e-9 {
        (lo / 2.0, hi * 2.0)
    } else {
        (lo / 1.25, hi * 1.6)
    };
    (a > 0.0 && b.is_finite() && a < b).then_some((a, b))
}

fn finite_min_max(values: impl IntoIterator<Item = f64>) -> Option<(f64, f64)> {
    values
        .into_iter()
        .filter(|v| v.is_finite())
        .fold(None, |acc, v| match acc {
            None => Some((v, v)),
            Some((lo, hi)) => Some((lo.min(v), hi.max(v))),
        })
}

/// Tick label for integer positions (nodes, ranks, counts); empty between integers.
fn fmt_int(v: &f64) -> String {
    if (v - v.round()).abs() < 1e-6 {
        format!("{}", v.round() as i64)
    } else {
        String::new()
    }
}

/// Tick label with about three significant digits, scientific for very small or large magnitudes.
fn fmt_num(v: &f64) -> String {
    let a = v.abs();
    if a < 1e-12 {
        return "0".to_string();
    }
    if !(1e-4..1e5).contains(&a) {
        return format!("{v:.1e}");
    }
    let decimals = (2 - a.log10().floor() as i32).max(0) as usize;
    let s = format!("{v:.decimals$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn well_formed(svg: &str) {
        let s = svg.trim();
        assert!(
            s.starts_with("<svg") || s.starts_with("<?xml"),
            "start: {}",
            &s[..s.len().min(80)]
        );
        assert!(s.contains("<svg"));
        assert!(s.ends_with("</svg>"), "end: {}", &s[s.len().saturating_sub(80)..]);
        assert!(!s.contains("NaN") && !s.contains("inf"), "non-finite number in SVG");
    }

    fn boxes(n: usize) -> Vec<NodeBox> {
        (1..=n)
            .map(|i| {
                let m = 0.001 + 0.0006 * i as f64;
                NodeBox {
                    node: i,
                    min: m * 0.5,
                    q1: m * 0.8,
                    median: m,
                    q3: m * 1.3,
                    max: m * 2.0,
                    sensor: i == 1 || i == n,
                }
            })
            .collect()
    }

    #[test]
    fn plots_boxplot_has_title_labels_and_parameter_panel() {
        let omega: Vec<f64> = (0..15).map(|i| 0.96 + 0.006 * i as f64).collect();
        let svg = node_boxplot("Kuramoto 15 nodes", &boxes(15), Some(("ω_i", &omega)), None).unwrap();
        well_formed(&svg);
        for text in ["Kuramoto 15 nodes", "node", ETA_LABEL, "ω_i", "sensor node", "median"] {
            assert!(svg.contains(text), "missing {text}");
        }
        let svg = node_boxplot("no parameter", &boxes(3), None, None).unwrap();
        well_formed(&svg);
        assert!(svg.contains(ETA_LABEL));
        let labels = ["alpha", "beta", "gamma"].map(String::from);
        let svg = node_boxplot("labelled", &boxes(3), None, Some(&labels)).unwrap();
        well_formed(&svg);
        for label in &labels {
            assert!(svg.contains(label.as_str()), "the x axis names node {label}");
        }
    }

    #[test]
    fn plots_ranked_sets_linear_and_log() {
        let sets: Vec<RankedPoint> = (0..105)
            .map(|i| {
                let eta = 0.001 * (1.0 + i as f64 * 0.1);
                RankedPoint {
                    label: format!("{{{}, {}}}", i % 15 + 1, 15 - i % 7),
                    eta,
                    q1: eta * 0.8,
                    q3: eta * 1.3,
                    ci: Some((eta * 0.95, eta * 1.05)),
                    like_best: i < 10,
                }
            })
            .collect();
        for log in [false, true] {
            let svg = ranked_sets("Ranked pairs", &sets, log).unwrap();
            well_formed(&svg);
            for text in [
                "Ranked pairs",
                "rank",
                ETA_LABEL,
                "{1, 15}",
                "ties as in the study",
                "bootstrap interval",
                "indistinguishable from the best",
            ] {
                assert!(svg.contains(text), "missing {text} (log {log})");
            }
        }
        // A zero value forces the linear fallback.
        let mut zero = sets.clone();
        zero[0].q1 = 0.0;
        let svg = ranked_sets("zero", &zero, true).unwrap();
        well_formed(&svg);
        assert!(!svg.contains("log scale"));
    }

    #[test]
    fn plots_eta_vs_count_and_scatter() {
        let series = vec![
            (
                "best".to_string(),
                vec![
                    (1, 0.01, 0.008, 0.012),
                    (2, 0.004, 0.003, 0.005),
                    (3, 0.002, 0.0015, 0.0025),
                ],
            ),
            (
                "median".to_string(),
                vec![
                    (1, 0.02, 0.015, 0.03),
                    (2, 0.01, 0.008, 0.012),
                    (3, 0.005, 0.004, 0.006),
                ],
            ),
        ];
        let svg = eta_vs_count("η by sensor count", &series).unwrap();
        well_formed(&svg);
        for text in ["η by sensor count", "number of sensors", ETA_LABEL, "best", "median"] {
            assert!(svg.contains(text), "missing {text}");
        }
        let pts: Vec<(f64, f64)> = (0..50).map(|i| (i as f64 * 0.1, 0.001 + 0.0001 * i as f64)).collect();
        let svg = scatter("mean path length", &pts, Some(0.8123), Some(0.64)).unwrap();
        well_formed(&svg);
        for text in ["mean path length", "Spearman ρ = 0.812", "Kendall τ = 0.640", ETA_LABEL] {
            assert!(svg.contains(text), "missing {text}");
        }
        assert!(!svg.contains("log scale"), "0 … 4.9 is linear");
        // δ_o over six decades: a log x axis with ticks at powers of ten, η (one decade) stays linear.
        let pts: Vec<(f64, f64)> = (0..7).map(|i| (10f64.powi(-i), 0.001 * (1.0 + i as f64))).collect();
        let svg = scatter("delta_o", &pts, Some(-0.9), None).unwrap();
        well_formed(&svg);
        assert!(svg.contains("delta_o, log scale"));
        assert!(!svg.contains(&format!("{ETA_LABEL}, log scale")));
        for tick in ["1.0e-5", "0.001", "0.1"] {
            assert!(svg.contains(&format!("\n{tick}\n")), "missing tick {tick}");
        }
        // A value at or below zero keeps the axis linear.
        let mixed = [(0.0, 0.001), (1e-6, 0.002), (1.0, 0.003)];
        assert!(!scatter("delta_o", &mixed, None, None).unwrap().contains("log scale"));
    }

    #[test]
    fn plots_degenerate_inputs_do_not_panic() {
        let nan = f64::NAN;
        for svg in [
            node_boxplot("empty", &[], None, None).unwrap(),
            node_boxplot("empty", &[], Some(("ω_i", &[])), None).unwrap(),
            ranked_sets("empty", &[], true).unwrap(),
            eta_vs_count("empty", &[]).unwrap(),
            eta_vs_count("empty", &[("a".to_string(), vec![])]).unwrap(),
            scatter("empty", &[], None, None).unwrap(),
            scatter("all nan", &[(nan, 1.0), (1.0, nan)], Some(nan), None).unwrap(),
        ] {
            well_formed(&svg);
            assert!(svg.contains("no data"));
        }
        let flat = NodeBox {
            node: 1,
            min: 0.5,
            q1: 0.5,
            median: 0.5,
            q3: 0.5,
            max: 0.5,
            sensor: false,
        };
        let bad = NodeBox {
            node: 2,
            min: nan,
            ..flat.clone()
        };
        let zero = NodeBox {
            node: 3,
            min: 0.0,
            q1: 0.0,
            median: 0.0,
            q3: 0.0,
            max: 0.0,
            sensor: true,
        };
        for svg in [
            node_boxplot(
                "flat",
                &[flat.clone(), bad.clone()],
                Some(("a_i", &[1.0, 1.0, f64::INFINITY])),
                None,
            )
            .unwrap(),
            node_boxplot("zero", &[zero], Some(("a_i", &[0.0, 0.0, 0.0])), None).unwrap(),
            node_boxplot("bad", &[bad], None, None).unwrap(),
            ranked_sets(
                "flat",
                &[RankedPoint {
                    label: "{1}".into(),
                    eta: 0.0,
                    q1: nan,
                    q3: 0.0,
                    ci: Some((nan, 0.0)),
                    like_best: true,
                }],
                true,
            )
            .unwrap(),
            ranked_sets(
                "one",
                &[RankedPoint {
                    label: "{1}".into(),
                    eta: 2.0,
                    q1: 2.0,
                    q3: 2.0,
                    ci: Some((2.0, 2.0)),
                    like_best: true,
                }],
                true,
            )
            .unwrap(),
            ranked_sets(
                "nan",
                &[RankedPoint {
                    label: "{1}".into(),
                    eta: nan,
                    q1: 1.0,
                    q3: 2.0,
                    ci: None,
                    like_best: false,
                }],
                false,
            )
            .unwrap(),
            eta_vs_count(
                "flat",
                &[("a".to_string(), vec![(2, 1.0, 1.0, 1.0), (2, nan, nan, nan)])],
            )
            .unwrap(),
            scatter("flat", &[(1.0, 1.0), (1.0, 1.0)], None, Some(f64::INFINITY)).unwrap(),
        ] {
            well_formed(&svg);
        }
        assert!(fmt_num(&0.0015).eq("0.0015") && fmt_num(&1e-7).contains('e') && fmt_num(&2.0) == "2");
    }
}
