//! The filter checked: its configuration, what each sensor measures, the
//! experiment (truth + filter), and the record of every filter setting used.

use netobs_dynamics::{Model, NormalizeDefault, VarMask};
use netobs_filter::{
    COLLAPSED_NORM, Experiment, FilterConfig, FilterKind, FilterParams, HopDistances, Normalization, Precision,
    ProcessNoise, Resampler, collapsed_norms,
};
use serde::{Deserialize, Serialize};

use super::model::ModelSetup;
use super::search::check_runs;
use crate::error::{Result, input, setting};
use crate::settings::{Estimator, FilterSettings, Normalize, PrecisionChoice, Resample};

/// Checked filter settings with what each sensor measures.
#[derive(Debug)]
pub struct FilterSetup {
    pub config: FilterConfig,
    pub measure: VarMask,
    pub runs: u64,
    pub normalization: Normalization,
    pub record: FilterRecord,
}

/// Every filter setting actually used.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct FilterRecord {
    pub filter: String,
    pub measure: String,
    pub particles: usize,
    pub runs: u64,
    pub sigma_w: SigmaRecord,
    pub sigma_v: f64,
    pub resample: String,
    pub threshold: f64,
    pub normalize: String,
    pub precision: String,
    /// EnKF: the localisation half-width in hops (absent: global).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub localize: Option<f64>,
    /// EnKF: the inflation factor.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub inflation: Option<f64>,
}

fn precision(kind: PrecisionChoice) -> Precision {
    match kind {
        PrecisionChoice::Auto => Precision::Auto,
        PrecisionChoice::F64 => Precision::F64,
        PrecisionChoice::F32 => Precision::F32,
    }
}

/// σ_w as recorded: one number, or one per node variable.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum SigmaRecord {
    One(f64),
    PerVariable(std::collections::BTreeMap<String, f64>),
}

impl std::fmt::Display for SigmaRecord {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            SigmaRecord::One(s) => write!(f, "{s}"),
            SigmaRecord::PerVariable(per) => {
                let parts: Vec<String> = per.iter().map(|(v, s)| format!("{v} {s}")).collect();
                f.write_str(&parts.join(", "))
            }
        }
    }
}

impl SigmaRecord {
    fn of(noise: ProcessNoise, layout: &netobs_dynamics::StateLayout) -> Self {
        match noise.single() {
            Some(s) => SigmaRecord::One(s),
            None => SigmaRecord::PerVariable(
                layout
                    .variables()
                    .iter()
                    .cloned()
                    .zip(noise.values().iter().copied())
                    .collect(),
            ),
        }
    }
}

impl FilterSetup {
    /// Checks `args` for `model`; σ_w, σ_v, the measured variables and the
    /// normalisation default to the model's own.
    pub fn new(args: &FilterSettings, setup: &ModelSetup) -> Result<Self> {
        let model = &setup.model;
        let layout = model.layout();
        let measure_spec = args.measure.clone().unwrap_or_else(|| setup.default_measure());
        let measure = VarMask::parse(&measure_spec, &layout)?;
        check_runs(args.runs)?;
        let resampler = match args.resample {
            Resample::Systematic => Resampler::Systematic,
            Resample::Multinomial => Resampler::Multinomial,
            Resample::Stratified => Resampler::Stratified,
            Resample::Residual => Resampler::Residual,
        };
        let file_defaults = match model {
            Model::File(f) => Some(f.spec().defaults()),
            _ => None,
        };
        let normalization = match args.normalize {
            Some(Normalize::PerNode) => Normalization::PerNode,
            Some(Normalize::Global) => Normalization::Global,
            Some(Normalize::PerVariable) => Normalization::PerVariable,
            None => match file_defaults.map(|d| d.normalize) {
                Some(NormalizeDefault::PerVariable) => Normalization::PerVariable,
                Some(NormalizeDefault::PerNode) | None => Normalization::PerNode,
            },
        };
        let sigma_w = match (&args.sigma_w, file_defaults) {
            (Some(given), _) => ProcessNoise::per_variable(given)?,
            (None, Some(d)) => ProcessNoise::per_variable(&d.sigma_w)?,
            (None, None) => ProcessNoise::from(match model {
                Model::Rossler(_) => 0.01,
                _ => 0.1,
            }),
        };
        let sigma_v = args.sigma_v.or(file_defaults.map(|d| d.sigma_v)).unwrap_or(0.1);
        let kind = match args.filter {
            Estimator::Pf => {
                let ensemble_only = [
                    ("localize", args.localize.is_some()),
                    ("inflation", args.inflation != FilterSettings::default().inflation),
                ];
                if let Some((name, _)) = ensemble_only.iter().find(|(_, given)| *given) {
                    return Err(input(format!(
                        "{} applies only to the ensemble Kalman filter ({} set to enkf)",
                        setting(name),
                        setting("filter")
                    )));
                }
                FilterKind::Particle
            }
            Estimator::Enkf => FilterKind::EnsembleKalman {
                localize: args.localize,
                inflation: args.inflation,
            },
        };
        let config = FilterParams {
            kind,
            particles: args.particles,
            threshold: args.threshold,
            resampler,
            sigma_w,
            sigma_v,
            precision: precision(args.precision),
        }
        .check()?;
        let ensemble = matches!(kind, FilterKind::EnsembleKalman { .. });
        let record = FilterRecord {
            filter: kind.name().into(),
            localize: args.localize,
            inflation: ensemble.then_some(args.inflation),
            measure: measure.letters(&layout),
            particles: config.particles(),
            runs: args.runs,
            sigma_w: SigmaRecord::of(sigma_w, &layout),
            sigma_v: config.sigma_v(),
            resample: resampler.name().into(),
            threshold: config.threshold(),
            normalize: normalization.name().into(),
            precision: config.precision().name().into(),
        };
        Ok(FilterSetup {
            config,
            measure,
            runs: args.runs,
            normalization,
            record,
        })
    }
}

/// Simulates the truth and pairs it with the filter; the record then names the
/// precision the runs use (what `auto` resolved to). `warn` hears about state
/// norms that barely move.
pub fn experiment(model: &ModelSetup, filter: &mut FilterSetup, warn: &dyn Fn(&str)) -> Result<Experiment<Model>> {
    let experiment = Experiment::new(
        model.model.clone(),
        model.model.layout(),
        &model.x0,
        model.grid,
        filter.config,
        model.record.seed,
    )?;
    let experiment = match filter.config.kind() {
        FilterKind::EnsembleKalman { localize: Some(_), .. } => {
            let n = model.graph.node_count();
            experiment.with_hop_distances(HopDistances::new(n, model.graph.skeleton_hops()))?
        }
        _ => experiment,
    };
    filter.record.precision = experiment.precision().name().into();
    if let Some(warning) = collapsed_norm_warning(&experiment, filter.normalization) {
        warn(&warning);
    }
    Ok(experiment)
}

/// A warning when a node's state norm barely moves beside its variables (an
/// oscillator on a circle): dividing by the norm's range then inflates η.
fn collapsed_norm_warning(experiment: &Experiment<Model>, normalization: Normalization) -> Option<String> {
    let nodes = collapsed_norms(experiment.truth(), experiment.layout(), normalization);
    if nodes.is_empty() {
        return None;
    }
    let shown: Vec<String> = nodes.iter().take(8).map(|i| (i + 1).to_string()).collect();
    let more = if nodes.len() > 8 {
        format!(" and {} more", nodes.len() - 8)
    } else {
        String::new()
    };
    Some(format!(
        "the state norm of node{} {}{more} ranges over less than {}% of its variables' ranges (second half of the truth), so {normalize} {} divides by a near-constant and inflates η; {normalize} per-variable divides each variable's error by its own range",
        if nodes.len() == 1 { "" } else { "s" },
        shown.join(", "),
        COLLAPSED_NORM * 100.0,
        normalization.name(),
        normalize = setting("normalize"),
    ))
}
