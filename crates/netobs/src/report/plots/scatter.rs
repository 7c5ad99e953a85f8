//! η against one measure, with the rank correlations.

use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::{
    COLOURS, ETA_LABEL, FONT, HEIGHT, HouseStyle, LABEL, WIDTH, caption_size, finite_min_max, fmt_num, log_range,
    log_ticks, no_data, padded_range,
};
use crate::error::Result;

/// Scatter of η (y) against a measure (x), with the rank correlations in the title.
/// An axis whose values are all positive and span at least two decades is drawn
/// on a log scale (δ_o and the Gramian often span many).
pub fn scatter(measure: &str, points: &[(f64, f64)], spearman: Option<f64>, kendall: Option<f64>) -> Result<String> {
    let mut title = format!("η vs {measure}");
    let corr: Vec<String> = [("Spearman ρ", spearman), ("Kendall τ", kendall)]
        .into_iter()
        .filter_map(|(name, v)| {
            v.map(|v| {
                if v.is_finite() {
                    format!("{name} = {v:.3}")
                } else {
                    format!("{name} = n/a")
                }
            })
        })
        .collect();
    if !corr.is_empty() {
        title = format!("{title} ({})", corr.join(", "));
    }
    let pts: Vec<(f64, f64)> = points
        .iter()
        .copied()
        .filter(|p| p.0.is_finite() && p.1.is_finite())
        .collect();
    if pts.is_empty() {
        return no_data(&title, WIDTH, HEIGHT);
    }
    let x = ScatterAxis::of(pts.iter().map(|p| p.0));
    let y = ScatterAxis::of(pts.iter().map(|p| p.1));
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (WIDTH, HEIGHT)).into_drawing_area();
        root.fill(&WHITE)?;
        let mut chart = ChartBuilder::on(&root)
            .caption(&title, (FONT, caption_size(&title)))
            .margin(15)
            .margin_right(25)
            .x_label_area_size(50)
            .y_label_area_size(80)
            .build_cartesian_2d(x.range.0..x.range.1, y.range.0..y.range.1)?;
        let mut mesh = chart.configure_mesh();
        mesh.x_labels(10)
            .x_label_formatter(&fmt_num)
            .y_labels(8)
            .y_label_formatter(&fmt_num)
            .x_desc(x.describe(measure))
            .y_desc(y.describe(ETA_LABEL))
            .house_style();
        // On a log axis plotters would label log10 values; draw 1-2-5 ticks ourselves.
        if x.ticks.is_some() {
            mesh.x_labels(0).x_label_formatter(&|_| String::new()).disable_x_mesh();
        }
        if y.ticks.is_some() {
            mesh.y_labels(0).y_label_formatter(&|_| String::new()).disable_y_mesh();
        }
        mesh.draw()?;
        let grid = BLACK.mix(0.12);
        if let Some(ticks) = &x.ticks {
            let style = TextStyle::from((FONT, LABEL).into_font()).pos(Pos::new(HPos::Center, VPos::Top));
            for &v in ticks {
                let at = v.log10();
                chart.draw_series(std::iter::once(PathElement::new(
                    vec![(at, y.range.0), (at, y.range.1)],
                    grid,
                )))?;
                let (px, py) = chart.backend_coord(&(at, y.range.0));
                root.draw(&PathElement::new(vec![(px, py), (px, py + 5)], BLACK))?;
                root.draw(&Text::new(fmt_num(&v), (px, py + 8), style.clone()))?;
            }
        }
        if let Some(ticks) = &y.ticks {
            let style = TextStyle::from((FONT, LABEL).into_font()).pos(Pos::new(HPos::Right, VPos::Center));
            for &v in ticks {
                let at = v.log10();
                chart.draw_series(std::iter::once(PathElement::new(
                    vec![(x.range.0, at), (x.range.1, at)],
                    grid,
                )))?;
                let (px, py) = chart.backend_coord(&(x.range.0, at));
                root.draw(&PathElement::new(vec![(px - 5, py), (px, py)], BLACK))?;
                root.draw(&Text::new(fmt_num(&v), (px - 8, py), style.clone()))?;
            }
        }
        let radius = if pts.len() <= 200 { 4 } else { 2 };
        chart.draw_series(
            pts.iter()
                .map(|&(px, py)| Circle::new((x.place(px), y.place(py)), radius, COLOURS[0].mix(0.6).filled())),
        )?;
        root.present()?;
    }
    Ok(svg)
}

/// One axis of a scatter: linear, or log10 (values drawn at log10 v, with ticks
/// at 1-2-5 × 10^k) when every value is positive and they span ≥ 2 decades.
struct ScatterAxis {
    /// The drawn range (in log10 units on a log axis).
    range: (f64, f64),
    /// Tick values of a log axis; `None` for a linear one.
    ticks: Option<Vec<f64>>,
}

impl ScatterAxis {
    fn of(values: impl Iterator<Item = f64> + Clone) -> Self {
        let positive = values.clone().all(|v| v > 0.0);
        if positive
            && let Some((lo, hi)) = finite_min_max(values.clone())
            && hi / lo >= 100.0
            && let Some((a, b)) = log_range(values.clone())
        {
            return ScatterAxis {
                range: (a.log10(), b.log10()),
                ticks: Some(log_ticks(a, b)),
            };
        }
        ScatterAxis {
            range: padded_range(values).unwrap_or((0.0, 1.0)),
            ticks: None,
        }
    }

    fn place(&self, v: f64) -> f64 {
        if self.ticks.is_some() { v.log10() } else { v }
    }

    fn describe(&self, name: &str) -> String {
        if self.ticks.is_some() {
            format!("{name}, log scale")
        } else {
            name.to_string()
        }
    }
}
