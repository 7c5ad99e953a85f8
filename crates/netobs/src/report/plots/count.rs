//! η against the number of sensors.

use plotters::prelude::*;

use super::{
    COLOURS, ETA_LABEL, FONT, HEIGHT, HouseStyle, WIDTH, caption_size, fmt_int, fmt_num, legend, no_data, padded_range,
};
use crate::error::Result;

/// One point of [`eta_vs_count`]: `(k, eta, q1, q3)`.
pub type CountPoint = (usize, f64, f64, f64);

/// η against number of sensors with IQR error bars, one series per label; each point is `(k, eta, q1, q3)`.
pub fn eta_vs_count(title: &str, series: &[(String, Vec<CountPoint>)]) -> Result<String> {
    let series: Vec<(&str, Vec<CountPoint>)> = series
        .iter()
        .map(|(label, pts)| {
            (
                label.as_str(),
                pts.iter().copied().filter(|p| p.1.is_finite()).collect::<Vec<_>>(),
            )
        })
        .filter(|(_, pts)| !pts.is_empty())
        .collect();
    if series.is_empty() {
        return no_data(title, WIDTH, HEIGHT);
    }
    let ks = || series.iter().flat_map(|(_, pts)| pts.iter().map(|p| p.0));
    let (k0, k1) = (ks().min().unwrap_or(1), ks().max().unwrap_or(1));
    let (lo, hi) = padded_range(
        series
            .iter()
            .flat_map(|(_, pts)| pts.iter().flat_map(|p| [p.1, p.2, p.3])),
    )
    .unwrap_or((0.0, 1.0));
    let m = series.len();
    let dodge = |i: usize| {
        if m == 1 {
            0.0
        } else {
            (i as f64 - (m - 1) as f64 / 2.0) * 0.3 / m as f64
        }
    };

    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (WIDTH, HEIGHT)).into_drawing_area();
        root.fill(&WHITE)?;
        let mut chart = ChartBuilder::on(&root)
            .caption(title, (FONT, caption_size(title)))
            .margin(15)
            .margin_right(25)
            .x_label_area_size(50)
            .y_label_area_size(80)
            .build_cartesian_2d((k0 as f64 - 0.5)..(k1 as f64 + 0.5), lo..hi)?;
        chart
            .configure_mesh()
            .x_labels((k1 - k0 + 1).min(20) + 1)
            .x_label_formatter(&fmt_int)
            .y_labels(8)
            .y_label_formatter(&fmt_num)
            .x_desc("number of sensors")
            .y_desc(ETA_LABEL)
            .house_style()
            .draw()?;
        for (i, (label, pts)) in series.iter().enumerate() {
            let colour = COLOURS[i % COLOURS.len()];
            let dx = dodge(i);
            let bar = colour.mix(0.7).stroke_width(1);
            chart.draw_series(pts.iter().filter(|p| p.2.is_finite() && p.3.is_finite()).map(|p| {
                let x = p.0 as f64 + dx;
                PathElement::new(vec![(x, p.2), (x, p.3)], bar)
            }))?;
            chart.draw_series(pts.iter().filter(|p| p.2.is_finite() && p.3.is_finite()).flat_map(|p| {
                let x = p.0 as f64 + dx;
                [p.2, p.3].map(|v| EmptyElement::at((x, v)) + PathElement::new(vec![(-4, 0), (4, 0)], bar))
            }))?;
            chart.draw_series(LineSeries::new(
                pts.iter().map(|p| (p.0 as f64 + dx, p.1)),
                colour.stroke_width(2),
            ))?;
            chart
                .draw_series(
                    pts.iter()
                        .map(|p| Circle::new((p.0 as f64 + dx, p.1), 4, colour.filled())),
                )?
                .label(*label)
                .legend(move |(x, y)| {
                    EmptyElement::at((x, y))
                        + PathElement::new(vec![(0, 0), (16, 0)], colour.stroke_width(2))
                        + Circle::new((8, 0), 4, colour.filled())
                });
        }
        legend(&mut chart, SeriesLabelPosition::UpperRight)?;
        root.present()?;
    }
    Ok(svg)
}
