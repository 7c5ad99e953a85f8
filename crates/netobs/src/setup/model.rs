//! The model checked on its graph: dynamics or a model file, time grid, initial
//! state, and the record of every model setting used.

use std::path::Path;
use std::sync::Arc;

use netobs_dynamics::{
    ChaoticSystem, CouplingVariable, Frequencies, KuramotoParams, Model, ModelSpec, RosslerParams, SensorSet, TimeGrid,
    VarMask,
};
use netobs_search::Heuristics;
use netobs_topology::{Graph, GraphSpec, PathLength, shown};
use serde::{Deserialize, Serialize};

use super::input::{graph, read_input};
use crate::error::{Error, Result, input, setting};
use crate::settings::{Distance, Dynamics, GraphInput, ModelSettings};

fn frequencies(choice: &str) -> Result<Frequencies> {
    Ok(match choice {
        "reference" => Frequencies::Reference,
        "sorted" => Frequencies::Sorted,
        "unimodal" => Frequencies::Unimodal,
        "random" => Frequencies::Random,
        list => Frequencies::Explicit(
            list.split(',')
                .map(|v| {
                    v.trim().parse::<f64>().map_err(|_| {
                        input(format!(
                            "{} `{}`: `{}` is not a number (give reference, sorted, unimodal, random or v1,v2,…)",
                            setting("omega"),
                            shown(choice),
                            shown(v)
                        ))
                    })
                })
                .collect::<Result<_>>()?,
        ),
    })
}

/// The model, its graph, its time grid and the truth's initial state.
#[derive(Debug)]
pub struct ModelSetup {
    pub graph: Graph,
    pub model: Model,
    pub grid: TimeGrid,
    pub x0: Vec<f64>,
    /// How the heuristics count path lengths.
    pub distance: Distance,
    pub record: ModelRecord,
}

impl ModelSetup {
    /// The variables a sensor measures unless `measure` says otherwise:
    /// Kuramoto x, a model file's `measure`, else y.
    pub fn default_measure(&self) -> String {
        match &self.model {
            Model::Kuramoto(_) => "x".into(),
            Model::File(f) => f.spec().defaults().measure.clone(),
            Model::Rossler(_) | Model::Chaotic(_) => "y".into(),
        }
    }

    /// The sensor set `sensors` (1-based nodes, e.g. `1,15` or `1:xz,15:y`; node
    /// labels on a graph file's graph) measuring `measure`; a single system (one
    /// node) may leave it out.
    pub fn sensor_set(&self, sensors: Option<&str>, measure: VarMask) -> Result<SensorSet> {
        let spec = match sensors {
            Some(spec) => spec,
            None if self.graph.node_count() == 1 => "1",
            None => {
                return Err(Error::Missing {
                    setting: "sensors",
                    example: "1,15",
                    instead: None,
                });
            }
        };
        let numbered = match self.graph.labels() {
            Some(labels) => numbered_sensors(spec, labels)?,
            None => spec.to_string(),
        };
        Ok(SensorSet::parse(&numbered, measure, &self.model.layout())?)
    }

    /// `transient` in seconds, default 20% of the horizon; must leave samples.
    pub fn transient(&self, given: Option<f64>) -> Result<f64> {
        let horizon = self.grid.horizon();
        let transient = given.unwrap_or(0.2 * horizon);
        if transient.is_finite() && (0.0..horizon).contains(&transient) {
            Ok(transient)
        } else {
            Err(input(format!(
                "{} {transient}: must lie in [0, horizon = {horizon})",
                setting("transient")
            )))
        }
    }

    /// The graph heuristics for this model: its node parameter, path lengths as
    /// the settings count them.
    pub fn heuristics(&self) -> Heuristics {
        let length = match self.distance {
            Distance::Hops => PathLength::Hops,
            Distance::Weighted => PathLength::Weighted,
        };
        Heuristics::with_length(&self.graph, self.model.node_parameter().map(|p| p.values), length)
    }

    /// Warnings about the graph: dropped edges, several components.
    pub fn graph_warnings(&self) -> Vec<String> {
        let mut warnings = self.graph.warnings().to_vec();
        if !self.graph.is_connected() {
            warnings.push(format!(
                "graph `{}` is disconnected ({} components)",
                self.graph.name(),
                self.graph.components()
            ));
        }
        warnings
    }
}

/// A sensor spec over node labels (`a,b` or `a:xz,b:y`) as one over 1-based node numbers.
pub(crate) fn numbered_sensors(spec: &str, labels: &[String]) -> Result<String> {
    let items: Result<Vec<String>> = spec
        .split(',')
        .map(|item| {
            let (label, vars) = match item.trim().rsplit_once(':') {
                Some((label, vars)) if !labels.iter().any(|l| l == item.trim()) => (label, Some(vars)),
                _ => (item.trim(), None),
            };
            let node = labels.iter().position(|l| l == label).ok_or_else(|| {
                input(format!(
                    "{} `{}`: node `{}` is not in the graph",
                    setting("sensors"),
                    shown(spec),
                    shown(label)
                ))
            })?;
            Ok(match vars {
                Some(vars) => format!("{}:{vars}", node + 1),
                None => (node + 1).to_string(),
            })
        })
        .collect();
    Ok(items?.join(","))
}

/// Every model setting actually used.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct ModelRecord {
    pub graph: String,
    /// A graph read from a file or given as edges: FNV-1a (64-bit, hex) of its
    /// node count and edges, so a resume refuses another graph under the same name.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub graph_fingerprint: Option<String>,
    /// Some arc has no opposite with the same weight and data.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub directed: bool,
    /// Some arc has a weight other than 1.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub weighted: bool,
    /// The heuristics' path lengths, when not hops.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub distance: Option<String>,
    pub dynamics: String,
    /// The model file (its name and text), for a model file.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub model_file: Option<ModelFileRecord>,
    /// ρ of the built-in networks (a model file's parameters are in its text).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub coupling: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub couple: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub omega: Option<String>,
    /// The node parameter's values (ω_i or a_i), node 1 first.
    pub node_parameter: Option<NodeParameterRecord>,
    pub horizon: f64,
    pub dt: f64,
    pub steps: usize,
    pub seed: u64,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct NodeParameterRecord {
    pub name: String,
    pub values: Vec<f64>,
}

/// A model file as recorded: the path given and the text read, so a result
/// says exactly which equations produced it (and a resume refuses an edited file).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct ModelFileRecord {
    pub path: String,
    pub source: String,
    /// Parameters set for every node, in the order given.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub params: Vec<(String, f64)>,
}

/// The model file `path`, parsed and compiled, with parameters set to one value
/// for every node.
pub fn load_model_file(path: &Path, params: &[(String, f64)]) -> Result<Arc<ModelSpec>> {
    let text = read_input(path, "model file")?;
    Ok(Arc::new(ModelSpec::parse_with(
        &path.display().to_string(),
        &text,
        params,
    )?))
}

impl ModelSetup {
    /// Checks `args` into a model on its graph.
    pub fn new(args: &ModelSettings) -> Result<Self> {
        let missing_graph = || Error::Missing {
            setting: "graph",
            example: "chain15",
            instead: Some(("system", "a single system")),
        };
        let (graph, model, default_dt, default_horizon, couple, omega) = if let Some(path) = &args.model {
            let spec = load_model_file(path, &args.params)?;
            let graph = match &args.graph {
                Some(g) => graph(g, args)?,
                None => Graph::from_edges(spec.name(), 1, &[])?,
            };
            let model = Model::File(spec.bind(&graph, args.seed)?);
            let d = spec.defaults();
            (graph, model, d.dt, d.horizon, None, None)
        } else if let Some(name) = &args.system {
            let system = ChaoticSystem::by_name(name)?;
            let graph = Graph::from_edges(name.as_str(), 1, &[])?;
            (graph, Model::Chaotic(system), system.default_step(), 200.0, None, None)
        } else {
            let graph = graph(args.graph.as_ref().ok_or_else(missing_graph)?, args)?;
            match args.dynamics {
                Dynamics::Kuramoto => {
                    let params = KuramotoParams {
                        coupling: args.coupling,
                        frequencies: frequencies(&args.omega)?,
                    };
                    let model = Model::Kuramoto(params.check(&graph, args.seed)?);
                    (graph, model, 0.1, 500.0, None, Some(args.omega.clone()))
                }
                Dynamics::Rossler => {
                    let couple: CouplingVariable = args.couple.parse()?;
                    let params = RosslerParams {
                        coupling: args.coupling,
                        couple,
                        ..RosslerParams::default()
                    };
                    let model = Model::Rossler(params.check(&graph)?);
                    (graph, model, 0.01, 500.0, Some(couple.name()), None)
                }
            }
        };
        let dt = args.dt.unwrap_or(default_dt);
        let grid = TimeGrid::new(args.horizon.unwrap_or(default_horizon), dt)?;
        let x0 = model.initial_state(args.seed);
        let from_a_generator = match &args.graph {
            Some(GraphInput::Spec(spec)) => GraphSpec::parse(spec).is_ok(),
            Some(GraphInput::Edges(_)) => false,
            None => true,
        };
        let record = ModelRecord {
            graph: graph.name().to_string(),
            graph_fingerprint: (!from_a_generator).then(|| fingerprint(&graph)),
            directed: graph.is_directed(),
            weighted: graph.is_weighted(),
            distance: (args.distance == Distance::Weighted).then(|| "weighted".into()),
            dynamics: model.name().to_string(),
            model_file: match &model {
                Model::File(f) => Some(ModelFileRecord {
                    path: f.spec().file().to_string(),
                    source: f.spec().source().to_string(),
                    params: f.spec().overrides().to_vec(),
                }),
                _ => None,
            },
            coupling: match model {
                Model::Chaotic(_) => Some(0.0),
                Model::File(_) => None,
                Model::Kuramoto(_) | Model::Rossler(_) => Some(args.coupling),
            },
            couple: couple.map(Into::into),
            omega,
            node_parameter: model.node_parameter().map(|p| NodeParameterRecord {
                name: p.name.to_string(),
                values: p.values.to_vec(),
            }),
            horizon: grid.horizon(),
            dt,
            steps: grid.steps(),
            seed: args.seed,
        };
        Ok(ModelSetup {
            graph,
            model,
            grid,
            x0,
            distance: args.distance,
            record,
        })
    }
}

/// FNV-1a over the node count and the sorted edges (and labels), then, for a
/// directed or weighted graph or one with data, every arc with its weight and
/// every attribute value, as 16 hex digits.
fn fingerprint(graph: &Graph) -> String {
    let mut hash: u64 = 0xcbf2_9ce4_8422_2325;
    let mut eat = |bytes: &[u8]| {
        for &b in bytes {
            hash = (hash ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3);
        }
    };
    eat(&(graph.node_count() as u64).to_le_bytes());
    for &(u, v) in graph.edges() {
        eat(&(u as u64).to_le_bytes());
        eat(&(v as u64).to_le_bytes());
    }
    for label in graph.labels().unwrap_or_default() {
        eat(label.as_bytes());
        eat(&[0]);
    }
    let attributes: Vec<(&str, &[Option<f64>])> = graph
        .node_attribute_names()
        .map(|name| (name, graph.node_attribute(name).unwrap_or_default()))
        .chain(
            graph
                .edge_attribute_names()
                .map(|name| (name, graph.edge_attribute(name).unwrap_or_default())),
        )
        .collect();
    if graph.is_directed() || graph.is_weighted() || !attributes.is_empty() {
        eat(b"arcs");
        for a in graph.arcs() {
            eat(&(a.source as u64).to_le_bytes());
            eat(&(a.target as u64).to_le_bytes());
            eat(&a.weight.to_bits().to_le_bytes());
        }
        for (name, values) in attributes {
            eat(name.as_bytes());
            eat(&[0]);
            for v in values {
                eat(&v.map_or(u64::MAX, f64::to_bits).to_le_bytes());
            }
        }
    }
    format!("{hash:016x}")
}
