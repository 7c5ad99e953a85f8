//! Ranked sensor sets: η with IQR bars, best first.

use plotters::coord::ranged1d::{AsRangedCoord, ValueFormatter};
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::{
    Area, COLOURS, ETA_LABEL, FONT, HEIGHT, HouseStyle, LABEL, WIDTH, caption_size, fmt_int, fmt_num, legend,
    log_range, log_ticks, no_data, padded_range,
};
use crate::error::Result;

/// One sensor set in a ranking.
#[derive(Debug, Clone, PartialEq)]
pub struct RankedPoint {
    pub label: String,
    pub eta: f64,
    pub q1: f64,
    pub q3: f64,
    /// η's 95 % bootstrap interval.
    pub ci: Option<(f64, f64)>,
    /// Indistinguishable from the best set (paired, 95 %).
    pub like_best: bool,
}

/// Ranked sensor sets: η (point) with IQR error bars, best first, x = rank, labels of the first sets; `log_y` for a
/// log scale (linear if some value is not positive).
pub fn ranked_sets(title: &str, sets: &[RankedPoint], log_y: bool) -> Result<String> {
    let points: Vec<(f64, &RankedPoint)> = sets
        .iter()
        .enumerate()
        .filter(|(_, p)| p.eta.is_finite())
        .map(|(i, p)| (i as f64 + 1.0, p))
        .collect();
    if points.is_empty() {
        return no_data(title, WIDTH, HEIGHT);
    }
    let values = || {
        points
            .iter()
            .flat_map(|(_, p)| {
                [p.eta, p.q1, p.q3]
                    .into_iter()
                    .chain(p.ci.into_iter().flat_map(|(a, b)| [a, b]))
            })
            .filter(|v| v.is_finite())
    };
    let n = sets.len();
    // Few sets: each labelled above its error bar; many: a list of the best ones in the (empty) upper left.
    let listed = if n <= 12 { 0 } else { n.min(8) };
    let top_of = |p: &RankedPoint, log: bool| {
        if p.q3.is_finite() && (!log || p.q3 > 0.0) {
            p.q3.max(p.eta)
        } else {
            p.eta
        }
    };
    // Fraction of the plot height the list box takes (plot area ≈ 450 px high).
    let list_fraction = if listed == 0 {
        0.0
    } else {
        (listed as f64 * 18.0 + 30.0) / 450.0
    };
    let under_list = |log: bool| {
        points
            .iter()
            .filter(|(x, _)| *x <= 0.3 * n as f64)
            .map(|(_, p)| top_of(p, log))
            .fold(f64::NAN, f64::max)
    };
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (WIDTH, HEIGHT)).into_drawing_area();
        root.fill(&WHITE)?;
        let log = log_y && values().all(|v| v > 0.0);
        if log {
            let (lo, hi) = log_range(values()).unwrap_or((1e-3, 1.0));
            let (llo, mut lhi) = (lo.log10(), hi.log10());
            let left = under_list(true).log10();
            if left.is_finite() {
                lhi = lhi.max(llo + (left - llo) / (1.0 - list_fraction));
            } else if listed == 0 {
                // Head room for the labels above the points.
                lhi += 0.15 * (lhi - llo);
            }
            let hi = 10f64.powf(lhi);
            let ticks = log_ticks(lo, hi);
            draw_ranked(&root, title, &points, n, listed, (lo..hi).log_scale(), Some(&ticks))?;
        } else {
            let (lo, mut hi) = padded_range(values()).unwrap_or((0.0, 1.0));
            let left = under_list(false);
            if listed > 0 && left.is_finite() {
                hi = hi.max(lo + (left - lo) / (1.0 - list_fraction));
            } else if listed == 0 {
                hi += 0.15 * (hi - lo);
            }
            draw_ranked(&root, title, &points, n, listed, lo..hi, None)?;
        }
        root.present()?;
    }
    Ok(svg)
}

fn draw_ranked<Y>(
    root: &Area<'_>,
    title: &str,
    points: &[(f64, &RankedPoint)],
    n: usize,
    listed: usize,
    y: Y,
    log_ticks: Option<&[f64]>,
) -> Result<()>
where
    Y: AsRangedCoord<Value = f64>,
    Y::CoordDescType: ValueFormatter<f64>,
{
    let log = log_ticks.is_some();
    let x_range = 0.5..(n.max(1) as f64 + 0.5);
    let mut chart = ChartBuilder::on(root)
        .caption(title, (FONT, caption_size(title)))
        .margin(15)
        .margin_right(25)
        .x_label_area_size(55)
        .y_label_area_size(85)
        .build_cartesian_2d(x_range.clone(), y)?;
    let y_desc = if log {
        format!("{ETA_LABEL}, log scale")
    } else {
        ETA_LABEL.to_string()
    };
    let mut mesh = chart.configure_mesh();
    mesh.x_labels(n.min(20) + 1)
        .x_label_formatter(&fmt_int)
        .y_labels(8)
        .y_label_formatter(&fmt_num)
        .x_desc("rank (best first)")
        .y_desc(y_desc)
        .house_style();
    if log {
        // plotters puts only the powers of ten on a log axis; draw 1-2-5 ticks ourselves.
        mesh.y_labels(0).y_label_formatter(&|_| String::new()).disable_y_mesh();
    }
    mesh.draw()?;
    if let Some(ticks) = log_ticks {
        chart.draw_series(
            ticks
                .iter()
                .map(|&v| PathElement::new(vec![(x_range.start, v), (x_range.end, v)], BLACK.mix(0.12))),
        )?;
        let style = TextStyle::from((FONT, LABEL).into_font()).pos(Pos::new(HPos::Right, VPos::Center));
        for &v in ticks {
            let (px, py) = chart.backend_coord(&(x_range.start, v));
            root.draw(&PathElement::new(vec![(px - 5, py), (px, py)], BLACK))?;
            root.draw(&Text::new(fmt_num(&v), (px - 8, py), style.clone()))?;
        }
    }

    let bar = COLOURS[0].mix(0.6).stroke_width(1);
    let cap = (n > 0 && n <= 60).then_some(if n <= 20 { 5 } else { 2 });
    let with_iqr: Vec<(f64, f64, f64)> = points
        .iter()
        .filter(|(_, p)| p.q1.is_finite() && p.q3.is_finite() && (!log || (p.q1 > 0.0 && p.q3 > 0.0)))
        .map(|&(x, p)| (x, p.q1.min(p.q3), p.q1.max(p.q3)))
        .collect();
    chart
        .draw_series(
            with_iqr
                .iter()
                .map(|&(x, a, b)| PathElement::new(vec![(x, a), (x, b)], bar)),
        )?
        .label("IQR of the runs (ties as in the study)")
        .legend(move |(x, y)| PathElement::new(vec![(x + 8, y - 6), (x + 8, y + 6)], bar));
    if let Some(c) = cap {
        chart.draw_series(with_iqr.iter().flat_map(|&(x, a, b)| {
            [a, b].map(|v| EmptyElement::at((x, v)) + PathElement::new(vec![(-c, 0), (c, 0)], bar))
        }))?;
    }
    let ci_bar = COLOURS[1].mix(0.8).stroke_width(3);
    let with_ci: Vec<(f64, f64, f64)> = points
        .iter()
        .filter_map(|&(x, p)| p.ci.map(|(a, b)| (x, a, b)))
        .filter(|&(_, a, b)| a.is_finite() && b.is_finite() && (!log || a > 0.0))
        .collect();
    if !with_ci.is_empty() {
        chart
            .draw_series(
                with_ci
                    .iter()
                    .map(|&(x, a, b)| PathElement::new(vec![(x, a), (x, b)], ci_bar)),
            )?
            .label("η's 95% bootstrap interval")
            .legend(move |(x, y)| PathElement::new(vec![(x + 8, y - 6), (x + 8, y + 6)], ci_bar));
    }
    let radius = if n <= 40 { 4 } else { 3 };
    let compared = points.iter().any(|(_, p)| p.like_best);
    let like_best = if compared {
        "η, filled: indistinguishable from the best (paired, 95%)"
    } else {
        "η"
    };
    chart
        .draw_series(points.iter().map(|&(x, p)| {
            let style = if p.like_best || !compared {
                COLOURS[0].filled()
            } else {
                COLOURS[0].stroke_width(2)
            };
            Circle::new((x, p.eta), radius, style)
        }))?
        .label(like_best)
        .legend(move |(x, y)| Circle::new((x + 8, y), radius, COLOURS[0].filled()));

    if listed == 0 {
        let style = TextStyle::from((FONT, LABEL).into_font()).pos(Pos::new(HPos::Center, VPos::Bottom));
        chart.draw_series(points.iter().map(|&(x, p)| {
            let top = if p.q3.is_finite() && (!log || p.q3 > 0.0) {
                p.q3.max(p.eta)
            } else {
                p.eta
            };
            EmptyElement::at((x, top)) + Text::new(p.label.clone(), (0, -8), style.clone())
        }))?;
    } else {
        let lines: Vec<String> = std::iter::once(format!("best {listed} of {n}:"))
            .chain(
                points
                    .iter()
                    .take(listed)
                    .map(|(x, p)| format!("{x}. {}: η = {}", p.label, fmt_num(&p.eta))),
            )
            .collect();
        let y_top = chart.y_range().end;
        let (px, py) = chart.backend_coord(&(x_range.start, y_top));
        let width = lines.iter().map(|l| l.chars().count()).max().unwrap_or(0) as i32 * 8 + 20;
        let height = lines.len() as i32 * 18 + 12;
        let (x0, y0) = (px + 12, py + 10);
        root.draw(&Rectangle::new(
            [(x0, y0), (x0 + width, y0 + height)],
            WHITE.mix(0.85).filled(),
        ))?;
        root.draw(&Rectangle::new([(x0, y0), (x0 + width, y0 + height)], BLACK.mix(0.4)))?;
        let style = TextStyle::from((FONT, LABEL).into_font()).pos(Pos::new(HPos::Left, VPos::Top));
        for (i, line) in lines.iter().enumerate() {
            root.draw(&Text::new(
                line.as_str(),
                (x0 + 10, y0 + 8 + 18 * i as i32),
                style.clone(),
            ))?;
        }
    }
    legend(&mut chart, SeriesLabelPosition::LowerRight)?;
    Ok(())
}
