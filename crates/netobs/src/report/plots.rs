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
use plotters::coord::ranged1d::{AsRangedCoord, ValueFormatter};
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use crate::error::Result;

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

/// Distribution of η_i at one node.
#[derive(Debug, Clone, PartialEq)]
pub struct NodeBox {
    /// 1-based node number.
    pub node: usize,
    pub min: f64,
    pub q1: f64,
    pub median: f64,
    pub q3: f64,
    pub max: f64,
    /// Whether the node is a sensor (highlighted).
    pub sensor: bool,
}

impl NodeBox {
    fn is_finite(&self) -> bool {
        [self.min, self.q1, self.median, self.q3, self.max]
            .iter()
            .all(|v| v.is_finite())
    }
}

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

/// One point of [`eta_vs_count`]: `(k, eta, q1, q3)`.
pub type CountPoint = (usize, f64, f64, f64);

type Area<'a> = DrawingArea<SVGBackend<'a>, Shift>;

/// Boxplot of η_i per node (whiskers min..max, box Q1..Q3, median line; sensor nodes highlighted), with the node
/// parameter (ω_i or a_i; `values[i]` belongs to node i+1) as a stem plot in a panel above — the study's main figure
/// type.
/// `labels[i]` names node i+1 on the x axis (a graph file's labels; numbers without).
pub fn node_boxplot(
    title: &str,
    nodes: &[NodeBox],
    parameter: Option<(&str, &[f64])>,
    labels: Option<&[String]>,
) -> Result<String> {
    let node_label = |x: &f64| match labels {
        Some(labels) if (x - x.round()).abs() < 1e-6 && x.round() >= 1.0 && x.round() as usize <= labels.len() => {
            labels[x.round() as usize - 1].clone()
        }
        Some(_) => String::new(),
        None => fmt_int(x),
    };
    let boxes: Vec<&NodeBox> = nodes.iter().filter(|b| b.is_finite() && b.node >= 1).collect();
    if boxes.is_empty() {
        return no_data(title, WIDTH, BOX_HEIGHT);
    }
    let stems: Vec<(f64, f64, bool)> = parameter
        .map(|(_, values)| {
            values
                .iter()
                .enumerate()
                .filter(|(_, v)| v.is_finite())
                .map(|(i, &v)| (i as f64 + 1.0, v, nodes.iter().any(|b| b.node == i + 1 && b.sensor)))
                .collect()
        })
        .unwrap_or_default();

    let first = boxes
        .iter()
        .map(|b| b.node)
        .chain(stems.iter().map(|s| s.0 as usize))
        .min()
        .unwrap_or(1);
    let last = boxes
        .iter()
        .map(|b| b.node)
        .chain(stems.iter().map(|s| s.0 as usize))
        .max()
        .unwrap_or(1);
    let x_range = (first as f64 - 0.5)..(last as f64 + 0.5);
    let x_ticks = (last - first + 1).min(20) + 1;
    let y_label_area = 80;

    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (WIDTH, BOX_HEIGHT)).into_drawing_area();
        root.fill(&WHITE)?;
        let root = root.margin(8, 0, 0, 0).titled(title, (FONT, caption_size(title)))?;
        let (top, bottom) = if stems.is_empty() {
            (None, root.clone())
        } else {
            let (t, b) = root.split_vertically(root.dim_in_pixel().1 * 3 / 10);
            (Some(t), b)
        };

        if let (Some(top), Some((name, _))) = (top, parameter) {
            let (lo, hi) = padded_range(stems.iter().map(|s| s.1)).unwrap_or((-1.0, 1.0));
            let baseline = if lo <= 0.0 && hi >= 0.0 {
                0.0
            } else {
                stems.iter().map(|s| s.1).sum::<f64>() / stems.len() as f64
            };
            let mut chart = ChartBuilder::on(&top)
                .margin_left(10)
                .margin_right(20)
                .margin_top(5)
                .x_label_area_size(10)
                .y_label_area_size(y_label_area)
                .build_cartesian_2d(x_range.clone(), lo..hi)?;
            chart
                .configure_mesh()
                .disable_x_mesh()
                .x_labels(x_ticks)
                .x_label_formatter(&|_| String::new())
                .y_labels(4)
                .y_label_formatter(&fmt_num)
                .y_desc(name)
                .house_style()
                .draw()?;
            chart.draw_series(std::iter::once(PathElement::new(
                vec![(x_range.start, baseline), (x_range.end, baseline)],
                BLACK.mix(0.5).stroke_width(1),
            )))?;
            if baseline != 0.0 {
                let grey = BLACK.mix(0.6);
                let style = TextStyle::from((FONT, LABEL).into_font())
                    .color(&grey)
                    .pos(Pos::new(HPos::Right, VPos::Bottom));
                chart.draw_series(std::iter::once(
                    EmptyElement::at((x_range.end, baseline)) + Text::new("mean", (-4, -3), style),
                ))?;
            }
            chart.draw_series(stems.iter().map(|&(x, v, sensor)| {
                let colour = if sensor { SENSOR_NODE } else { COLOURS[0] };
                PathElement::new(vec![(x, baseline), (x, v)], colour.stroke_width(2))
            }))?;
            chart.draw_series(stems.iter().map(|&(x, v, sensor)| {
                let colour = if sensor { SENSOR_NODE } else { COLOURS[0] };
                Circle::new((x, v), 4, colour.filled())
            }))?;
        }

        let (lo, hi) =
            padded_range(boxes.iter().flat_map(|b| [b.min, b.max, b.q1, b.q3, b.median])).unwrap_or((0.0, 1.0));
        let mut chart = ChartBuilder::on(&bottom)
            .margin_left(10)
            .margin_right(20)
            .margin_top(10)
            .margin_bottom(10)
            .x_label_area_size(50)
            .y_label_area_size(y_label_area)
            .build_cartesian_2d(x_range, lo..hi)?;
        chart
            .configure_mesh()
            .disable_x_mesh()
            .x_labels(x_ticks)
            .x_label_formatter(&node_label)
            .y_labels(8)
            .y_label_formatter(&fmt_num)
            .x_desc("node")
            .y_desc(ETA_LABEL)
            .house_style()
            .draw()?;

        let whisker = BLACK.stroke_width(1);
        chart.draw_series(boxes.iter().flat_map(|b| {
            let x = b.node as f64;
            [
                PathElement::new(vec![(x, b.min), (x, b.q1)], whisker),
                PathElement::new(vec![(x, b.q3), (x, b.max)], whisker),
                PathElement::new(vec![(x - 0.15, b.min), (x + 0.15, b.min)], whisker),
                PathElement::new(vec![(x - 0.15, b.max), (x + 0.15, b.max)], whisker),
            ]
        }))?;
        for (sensor, colour, label) in [(false, OTHER_NODE, "other node"), (true, SENSOR_NODE, "sensor node")] {
            let group: Vec<&&NodeBox> = boxes.iter().filter(|b| b.sensor == sensor).collect();
            if group.is_empty() {
                continue;
            }
            chart
                .draw_series(group.iter().map(|b| {
                    let x = b.node as f64;
                    Rectangle::new([(x - 0.3, b.q1), (x + 0.3, b.q3)], colour.filled())
                }))?
                .label(label)
                .legend(move |(x, y)| Rectangle::new([(x, y - 6), (x + 16, y + 6)], colour.filled()));
        }
        chart.draw_series(boxes.iter().map(|b| {
            let x = b.node as f64;
            Rectangle::new([(x - 0.3, b.q1), (x + 0.3, b.q3)], BLACK.stroke_width(1))
        }))?;
        chart
            .draw_series(boxes.iter().map(|b| {
                let x = b.node as f64;
                PathElement::new(vec![(x - 0.3, b.median), (x + 0.3, b.median)], BLACK.stroke_width(3))
            }))?
            .label("median")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], BLACK.stroke_width(3)));
        legend(&mut chart, SeriesLabelPosition::UpperRight)?;
        root.present()?;
    }
    Ok(svg)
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
