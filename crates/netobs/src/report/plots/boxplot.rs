//! The study's main figure: η_i per node as boxes, the node parameter above.

use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::{
    BOX_HEIGHT, COLOURS, ETA_LABEL, FONT, HouseStyle, LABEL, OTHER_NODE, SENSOR_NODE, WIDTH, caption_size, fmt_int,
    fmt_num, legend, no_data, padded_range,
};
use crate::error::Result;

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
