//! Sensors and the measurement model y_k = C x_k + v_k.
//!
//! A sensor is a node plus which of its variables are measured; C selects those
//! state variables, so it is stored as the list of selected state indices.

use crate::error::shown;
use crate::{DynamicsError, StateLayout};

/// A non-empty subset of a node's variables, as a bit mask (bit v = variable v).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct VarMask(u8);

impl VarMask {
    /// Parses the measured variables against the layout's variable names: one
    /// name (`theta`), single letters run together (`y`, `xz`, `xyz`), or names
    /// joined by `+` (`v+w`).
    pub fn parse(spec: &str, layout: &StateLayout) -> Result<Self, DynamicsError> {
        let names = layout.variables();
        let err = |reason: String| DynamicsError::Measure {
            spec: spec.to_string(),
            reason,
        };
        if spec.is_empty() {
            return Err(err("no variable given".into()));
        }
        let items: Vec<String> = if names.iter().any(|n| n == spec) {
            vec![spec.to_string()]
        } else if spec.contains('+') {
            spec.split('+').map(|s| s.trim().to_string()).collect()
        } else {
            spec.chars().map(String::from).collect()
        };
        let mut bits = 0u8;
        for item in &items {
            let Some(v) = names.iter().position(|n| n == item) else {
                return Err(err(format!(
                    "unknown variable `{}`; this model's variables are {}",
                    shown(item),
                    names.join(", ")
                )));
            };
            if bits & (1 << v) != 0 {
                return Err(err(format!("variable `{}` given twice", shown(item))));
            }
            bits |= 1 << v;
        }
        Ok(VarMask(bits))
    }

    /// All of a node's variables.
    pub fn all(layout: &StateLayout) -> Self {
        VarMask(((1u16 << layout.vars_per_node()) - 1) as u8)
    }

    /// Just variable `v`.
    pub fn single(v: usize) -> Self {
        VarMask(1 << v)
    }

    pub fn contains(self, v: usize) -> bool {
        self.0 & (1 << v) != 0
    }

    pub fn bits(self) -> u8 {
        self.0
    }

    /// The measured variables' names in layout order, e.g. `xz`, or joined by
    /// `+` when a name is longer than one letter (`v+w`).
    pub fn letters(self, layout: &StateLayout) -> String {
        let names: Vec<&str> = layout
            .variables()
            .iter()
            .enumerate()
            .filter(|(v, _)| self.contains(*v))
            .map(|(_, n)| n.as_str())
            .collect();
        let joiner = if layout.variables().iter().all(|n| n.chars().count() == 1) {
            ""
        } else {
            "+"
        };
        names.join(joiner)
    }
}

/// One sensor: a node (0-based) and its measured variables.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct Sensor {
    pub node: usize,
    pub vars: VarMask,
}

/// A sensor set, sorted by node, each node at most once, never empty.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct SensorSet {
    sensors: Vec<Sensor>,
}

impl SensorSet {
    /// Sensors on `nodes` (0-based), each measuring `vars`.
    pub fn new(nodes: &[usize], vars: VarMask, layout: &StateLayout) -> Result<Self, DynamicsError> {
        let sensors: Vec<Sensor> = nodes.iter().map(|&node| Sensor { node, vars }).collect();
        Self::from_sensors(sensors, layout, &|| {
            nodes.iter().map(|n| (n + 1).to_string()).collect::<Vec<_>>().join(",")
        })
    }

    fn from_sensors(
        mut sensors: Vec<Sensor>,
        layout: &StateLayout,
        spec: &dyn Fn() -> String,
    ) -> Result<Self, DynamicsError> {
        let err = |reason: String| DynamicsError::Sensors { spec: spec(), reason };
        if sensors.is_empty() {
            return Err(err("no sensor given".into()));
        }
        for s in &sensors {
            if s.node >= layout.nodes() {
                return Err(err(format!(
                    "node {} is out of range (the graph has nodes 1..{})",
                    s.node + 1,
                    layout.nodes()
                )));
            }
        }
        sensors.sort();
        if let Some(w) = sensors.windows(2).find(|w| w[0].node == w[1].node) {
            return Err(err(format!("node {} is given twice", w[0].node + 1)));
        }
        Ok(SensorSet { sensors })
    }

    /// Parses `1,15` (1-based nodes, each measuring `default_vars`) or with per-node
    /// variables, `1:xz,15:y`; whitespace around items, ids and letters is ignored.
    /// Every error is one line naming the spec.
    pub fn parse(spec: &str, default_vars: VarMask, layout: &StateLayout) -> Result<Self, DynamicsError> {
        let err = |reason: String| DynamicsError::Sensors {
            spec: spec.to_string(),
            reason,
        };
        if spec.trim().is_empty() {
            return Err(err("no sensor given".into()));
        }
        let mut sensors = Vec::new();
        for (index, item) in spec.split(',').map(str::trim).enumerate() {
            if item.is_empty() {
                return Err(err(format!(
                    "item {} is empty (write e.g. 1,15 or 1:xz,15:y)",
                    index + 1
                )));
            }
            let (node, vars) = match item.split_once(':') {
                Some((n, v)) => {
                    let vars = VarMask::parse(v.trim(), layout).map_err(|e| match e {
                        DynamicsError::Measure { reason, .. } => err(reason),
                        other => other,
                    })?;
                    (n.trim(), vars)
                }
                None => (item, default_vars),
            };
            let id: usize = match node.parse() {
                Ok(0) => return Err(err("node id 0 (ids are 1-based)".into())),
                Ok(id) => id,
                // All digits but beyond usize: out of range like any id above N.
                Err(_) if !node.is_empty() && node.bytes().all(|b| b.is_ascii_digit()) => {
                    return Err(err(format!(
                        "node {node} is out of range (the graph has nodes 1..{})",
                        layout.nodes()
                    )));
                }
                Err(_) => {
                    return Err(err(format!(
                        "`{}` is not a node id (ids are 1-based integers)",
                        shown(node)
                    )));
                }
            };
            sensors.push(Sensor { node: id - 1, vars });
        }
        Self::from_sensors(sensors, layout, &|| spec.to_string())
    }

    pub fn sensors(&self) -> &[Sensor] {
        &self.sensors
    }

    pub fn len(&self) -> usize {
        self.sensors.len()
    }

    pub fn is_empty(&self) -> bool {
        self.sensors.is_empty()
    }

    /// Sensor nodes, 0-based.
    pub fn nodes(&self) -> Vec<usize> {
        self.sensors.iter().map(|s| s.node).collect()
    }

    /// The state indices C selects, in order.
    pub fn measured_states(&self, layout: &StateLayout) -> Vec<usize> {
        let mut rows = Vec::new();
        for s in &self.sensors {
            for v in 0..layout.vars_per_node() {
                if s.vars.contains(v) {
                    rows.push(layout.index(s.node, v));
                }
            }
        }
        rows
    }

    /// `1,15` when every sensor measures `uniform`, else `1:xz,15:y` (1-based).
    pub fn label(&self, layout: &StateLayout) -> String {
        let uniform = self.sensors.windows(2).all(|w| w[0].vars == w[1].vars);
        self.sensors
            .iter()
            .map(|s| {
                if uniform {
                    (s.node + 1).to_string()
                } else {
                    format!("{}:{}", s.node + 1, s.vars.letters(layout))
                }
            })
            .collect::<Vec<_>>()
            .join(",")
    }

    /// A 64-bit identity for keying random streams: the same set, the same key.
    pub fn key(&self) -> u64 {
        self.sensors.iter().fold(0x243f_6a88_85a3_08d3, |h, s| {
            crate::stream::mix64(h ^ ((s.node as u64) << 8 | u64::from(s.vars.bits())))
        })
    }
}

/// The measurement model y = C x + v with v ~ N(0, σ_v² I).
#[derive(Debug, Clone, PartialEq)]
pub struct Measurement {
    rows: Vec<usize>,
    sigma_v: f64,
}

impl Measurement {
    pub fn new(set: &SensorSet, layout: &StateLayout, sigma_v: f64) -> Result<Self, DynamicsError> {
        if !(sigma_v.is_finite() && sigma_v > 0.0) {
            return Err(DynamicsError::parameter(
                "sigma_v",
                sigma_v,
                "must be a positive finite number",
            ));
        }
        Ok(Measurement {
            rows: set.measured_states(layout),
            sigma_v,
        })
    }

    /// Indices of the measured state variables (the non-zero columns of C's rows).
    pub fn rows(&self) -> &[usize] {
        &self.rows
    }

    pub fn sigma_v(&self) -> f64 {
        self.sigma_v
    }

    /// Number of outputs m.
    pub fn outputs(&self) -> usize {
        self.rows.len()
    }

    /// C as a dense row-major m × n matrix.
    pub fn selection_matrix(&self, dim: usize) -> Vec<f64> {
        let mut c = vec![0.0; self.rows.len() * dim];
        for (r, &col) in self.rows.iter().enumerate() {
            c[r * dim + col] = 1.0;
        }
        c
    }

    /// y = C x + v, with `noise` the standard-normal draws scaled by σ_v here.
    pub fn observe(&self, x: &[f64], standard_noise: &[f64], y: &mut [f64]) {
        for (j, &row) in self.rows.iter().enumerate() {
            y[j] = x[row] + self.sigma_v * standard_noise[j];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rossler(n: usize) -> StateLayout {
        StateLayout::new(n, &["x", "y", "z"])
    }

    #[test]
    fn sensor_sets_select_the_measured_states() {
        let l = rossler(4);
        let set = SensorSet::parse("4,1", VarMask::parse("xz", &l).unwrap(), &l).unwrap();
        assert_eq!(set.nodes(), vec![0, 3]);
        assert_eq!(set.measured_states(&l), vec![0, 2, 9, 11]);
        assert_eq!(set.label(&l), "1,4");
        let m = Measurement::new(&set, &l, 0.1).unwrap();
        let c = m.selection_matrix(12);
        assert_eq!(c.iter().sum::<f64>(), 4.0);
        assert_eq!(c[12 + 2], 1.0);
        let x: Vec<f64> = (0..12).map(f64::from).collect();
        let mut y = [0.0; 4];
        m.observe(&x, &[1.0, 0.0, 0.0, -1.0], &mut y);
        assert_eq!(y, [0.1, 2.0, 9.0, 10.9]);
    }

    #[test]
    fn per_node_variables_and_labels() {
        let l = rossler(3);
        let set = SensorSet::parse("1:xz,3:y", VarMask::single(1), &l).unwrap();
        assert_eq!(set.measured_states(&l), vec![0, 2, 7]);
        assert_eq!(set.label(&l), "1:xz,3:y");
    }

    #[test]
    fn bad_sensor_specs_name_the_problem() {
        let l = rossler(3);
        let y = VarMask::single(1);
        let msg = |s: &str| SensorSet::parse(s, y, &l).unwrap_err().to_string();
        assert!(msg("0,1").contains("node id 0"));
        assert!(msg("1,4").contains("node 4 is out of range"));
        assert!(msg("2,2").contains("node 2 is given twice"));
        assert!(msg("a").contains("`a` is not a node id"));
        assert!(msg("1:w").contains("unknown variable `w`"));
        assert!(VarMask::parse("yy", &l).unwrap_err().to_string().contains("twice"));
    }

    #[test]
    fn sensor_spec_messages_are_one_line_and_name_the_spec() {
        let l = rossler(3);
        let y = VarMask::single(1);
        let msg = |s: &str| SensorSet::parse(s, y, &l).unwrap_err().to_string();
        assert_eq!(msg(""), "sensors ``: no sensor given");
        assert_eq!(msg("  "), "sensors `  `: no sensor given");
        assert_eq!(
            msg("1,,2"),
            "sensors `1,,2`: item 2 is empty (write e.g. 1,15 or 1:xz,15:y)"
        );
        assert_eq!(
            msg("1,2,"),
            "sensors `1,2,`: item 3 is empty (write e.g. 1,15 or 1:xz,15:y)"
        );
        assert_eq!(
            msg("1:q"),
            "sensors `1:q`: unknown variable `q`; this model's variables are x, y, z"
        );
        assert_eq!(msg("1:"), "sensors `1:`: no variable given");
        assert_eq!(
            msg("99999999999999999999999"),
            "sensors `99999999999999999999999`: node 99999999999999999999999 is out of range (the graph has nodes 1..3)"
        );
        assert_eq!(
            msg("1\n2"),
            "sensors `1\\n2`: `1\\n2` is not a node id (ids are 1-based integers)"
        );
        assert_eq!(
            VarMask::parse("x\u{7}", &l).unwrap_err().to_string(),
            "measure `x\\u{7}`: unknown variable `\\u{7}`; this model's variables are x, y, z"
        );
        // Whitespace around ids and letters is fine.
        let set = SensorSet::parse(" 1 : xz , 3 ", y, &l).unwrap();
        assert_eq!(set.label(&l), "1:xz,3:y");
    }

    #[test]
    fn keys_differ_between_sets() {
        let l = rossler(5);
        let y = VarMask::single(1);
        let a = SensorSet::parse("1,2", y, &l).unwrap();
        let b = SensorSet::parse("2,1", y, &l).unwrap();
        let c = SensorSet::parse("1,3", y, &l).unwrap();
        let d = SensorSet::parse("1,2", VarMask::single(0), &l).unwrap();
        assert_eq!(a.key(), b.key());
        assert_ne!(a.key(), c.key());
        assert_ne!(a.key(), d.key());
    }
}
