//! A statistic's spread over the draws of a sweep.

use plotters::prelude::*;

use super::{COLOURS, FONT, HEIGHT, HouseStyle, OTHER_NODE, WIDTH, caption_size, fmt_num, no_data, padded_range};
use crate::error::Result;

/// One statistic over the draws of a sweep: its name and its value per draw.
pub type DrawSeries = (String, Vec<f64>);

/// A box (quartiles, median) per statistic with every draw as a dot, over a
/// line at zero: how a statistic varies from draw to draw.
pub fn draw_statistics(title: &str, y_desc: &str, series: &[DrawSeries]) -> Result<String> {
    let series: Vec<(&str, Vec<f64>)> = series
        .iter()
        .map(|(name, v)| {
            (
                name.as_str(),
                v.iter().copied().filter(|x| x.is_finite()).collect::<Vec<f64>>(),
            )
        })
        .filter(|(_, v)| !v.is_empty())
        .collect();
    if series.is_empty() {
        return no_data(title, WIDTH, HEIGHT);
    }
    let (lo, hi) = padded_range(series.iter().flat_map(|(_, v)| v.iter().copied()).chain([0.0])).unwrap_or((-1.0, 1.0));
    let n = series.len();
    let names: Vec<String> = series.iter().map(|(name, _)| name.to_string()).collect();
    let label = move |x: &f64| {
        let i = x.round();
        if (x - i).abs() < 1e-6 && i >= 1.0 && i as usize <= names.len() {
            names[i as usize - 1].clone()
        } else {
            String::new()
        }
    };
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (WIDTH, HEIGHT)).into_drawing_area();
        root.fill(&WHITE)?;
        let x_range = 0.5..(n as f64 + 0.5);
        let mut chart = ChartBuilder::on(&root)
            .caption(title, (FONT, caption_size(title)))
            .margin(15)
            .margin_right(25)
            .x_label_area_size(55)
            .y_label_area_size(85)
            .build_cartesian_2d(x_range.clone(), lo..hi)?;
        chart
            .configure_mesh()
            .disable_x_mesh()
            .x_labels(n + 1)
            .x_label_formatter(&label)
            .y_labels(8)
            .y_label_formatter(&fmt_num)
            .y_desc(y_desc)
            .house_style()
            .draw()?;
        chart.draw_series(std::iter::once(PathElement::new(
            vec![(x_range.start, 0.0), (x_range.end, 0.0)],
            BLACK.mix(0.5).stroke_width(1),
        )))?;
        for (i, (_, values)) in series.iter().enumerate() {
            let x = i as f64 + 1.0;
            let mut sorted = values.clone();
            sorted.sort_by(f64::total_cmp);
            let q = |p: f64| crate::engine::quantile_sorted(&sorted, p);
            let (q1, median, q3) = (q(0.25), q(0.5), q(0.75));
            chart.draw_series(std::iter::once(Rectangle::new(
                [(x - 0.3, q1), (x + 0.3, q3)],
                OTHER_NODE.filled(),
            )))?;
            chart.draw_series(std::iter::once(Rectangle::new(
                [(x - 0.3, q1), (x + 0.3, q3)],
                BLACK.stroke_width(1),
            )))?;
            chart.draw_series(std::iter::once(PathElement::new(
                vec![(x - 0.3, median), (x + 0.3, median)],
                BLACK.stroke_width(3),
            )))?;
            // Draws spread sideways by their order, so equal values stay visible.
            let spread = values.len().max(2) as f64 - 1.0;
            chart.draw_series(
                values.iter().enumerate().map(|(j, &v)| {
                    Circle::new((x - 0.2 + 0.4 * j as f64 / spread, v), 3, COLOURS[0].mix(0.8).filled())
                }),
            )?;
        }
        root.present()?;
    }
    Ok(svg)
}
