//! The shared vocabulary of fitting: what a model kind is ([`ModelKind`], [`Kind`]), how a fit
//! is asked for ([`FitSettings`]), what it reports ([`FitReport`], [`FitProgress`]) and what it
//! returns ([`SavedModel`]). A leaf: it knows samples and model files, and no model.
//!
//! A kind is one file that implements [`Kind`] for a marker type, plus one line in
//! [`kinds`](crate::kinds). Its settings are a serde struct: [`FitSettings::params`] holds only
//! the fields a caller set, by name, and the registry rejects a name the kind does not have (so
//! `--lobes` given to `spatial` is an error, not silently ignored) before filling in defaults.

use crate::model_file::ModelFile;
use crate::samples::{SampleOptions, SampleReport, SampleSet};
use refshare_core::{Error, Reflectance, Result};
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use serde_json::{Map, Value};

/// What a kind is, for listings and for the checks that only concern RBF fits.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Family {
    /// A reflectance-sharing estimator (one or more RBF fits).
    Sharing,
    /// A model that combines models of other kinds (regions).
    Combinator,
    /// A baseline reflectance sharing is judged against.
    Baseline,
}

macro_rules! define_model_kind {
    ($($(#[$doc:meta])* $variant:ident $name:literal $family:ident $imp:path;)*) => {
        /// Every model kind refshare can fit, save and load (the list is in
        /// [`kinds`](crate::kinds)).
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
        #[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
        pub enum ModelKind {
            $(
                $(#[$doc])*
                #[serde(rename = $name)]
                #[cfg_attr(feature = "clap", value(name = $name))]
                $variant,
            )*
        }

        impl ModelKind {
            /// Every kind, in the order the CLI lists them.
            pub const ALL: &'static [ModelKind] = &[$(ModelKind::$variant),*];

            /// The name used on the command line and in model files (`"single-image"`...).
            pub fn name(self) -> &'static str {
                match self {
                    $(ModelKind::$variant => $name,)*
                }
            }

            /// Sharing estimator, combinator or baseline.
            pub fn family(self) -> Family {
                match self {
                    $(ModelKind::$variant => Family::$family,)*
                }
            }
        }
    };
}

crate::kinds::with_every_kind!(define_model_kind);

impl ModelKind {
    /// Parse [`ModelKind::name`] (any case); an unknown name is an error listing the known ones
    /// and the nearest.
    pub fn from_name(name: &str) -> Result<ModelKind> {
        let wanted = name.trim().to_ascii_lowercase();
        ModelKind::ALL.iter().copied().find(|k| k.name() == wanted).ok_or_else(|| {
            let names: Vec<&str> = ModelKind::ALL.iter().map(|k| k.name()).collect();
            Error::invalid(
                "model",
                format!("unknown model `{name}`{}; known: {}", did_you_mean(name, &names), names.join(", ")),
            )
        })
    }

    /// True for the reflectance-sharing (RBF) estimators.
    pub fn is_sharing(self) -> bool {
        self.family() == Family::Sharing
    }
}

impl std::fmt::Display for ModelKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// `" (did you mean `x`?)"` for the candidate nearest to `given` in edit distance, when it is
/// near enough to be a typo (or differs only in case or punctuation); empty otherwise.
pub fn did_you_mean(given: &str, candidates: &[&str]) -> String {
    let norm = |s: &str| s.to_ascii_lowercase().replace(['_', ' '], "-");
    let g = norm(given);
    let best = candidates.iter().map(|c| (edit_distance(&g, &norm(c)), *c)).min();
    match best {
        Some((d, c)) if d <= 2.max(g.len() / 3) => format!(" (did you mean `{c}`?)"),
        _ => String::new(),
    }
}

fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut prev = row[0];
        row[0] = i + 1;
        for (j, cb) in b.iter().enumerate() {
            let next = (prev + usize::from(ca != *cb)).min(row[j] + 1).min(row[j + 1] + 1);
            prev = row[j + 1];
            row[j + 1] = next;
        }
    }
    row[b.len()]
}

/// Everything a fit needs besides the samples.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FitSettings {
    /// Which model.
    pub kind: ModelKind,
    /// The kind's settings that differ from its defaults, by field name (`centres`, `m_xy`,
    /// `lobes`...); see each kind's settings type. Checked against the kind when fitting.
    #[serde(default)]
    pub params: Map<String, Value>,
    /// Seed of every random choice.
    #[serde(default)]
    pub seed: u64,
    /// How pixels become samples.
    #[serde(default)]
    pub samples: SampleOptions,
}

impl FitSettings {
    /// The kind's defaults, seed 0, default sampling.
    pub fn new(kind: ModelKind) -> FitSettings {
        FitSettings { kind, params: Map::new(), seed: 0, samples: SampleOptions::default() }
    }

    /// Typed settings of kind `K`; fields left `None` are not given (the kind's default applies).
    pub fn of<K: Kind>(settings: &K::Settings) -> FitSettings {
        let params = match serde_json::to_value(settings) {
            Ok(Value::Object(map)) => map.into_iter().filter(|(_, v)| !v.is_null()).collect(),
            _ => Map::new(),
        };
        FitSettings { params, ..FitSettings::new(K::KIND) }
    }

    /// Set one setting by field name (checked against the kind when fitting).
    pub fn with(mut self, key: &str, value: impl Serialize) -> FitSettings {
        self.params.insert(key.to_string(), serde_json::to_value(value).unwrap_or(Value::Null));
        self
    }

    /// With another seed.
    pub fn seeded(self, seed: u64) -> FitSettings {
        FitSettings { seed, ..self }
    }

    /// A setting that was set explicitly, if it has type `T`.
    pub fn param<T: DeserializeOwned>(&self, key: &str) -> Option<T> {
        self.params.get(key).and_then(|v| serde_json::from_value(v.clone()).ok())
    }
}

/// What a fit did, for the CLI's report and the experiments' tables.
#[derive(Debug, Default)]
pub struct FitReport {
    /// Samples kept and excluded, by reason.
    pub samples: SampleReport,
    /// Centres of the fitted RBF(s) (summed over the parts of multi-part models); 0 for baselines.
    pub centres: usize,
    /// The greedy rounds (of the last RBF fitted, for multi-part models).
    pub rounds: Vec<refshare_rbf::GreedyRound>,
    /// Wall-clock seconds of the whole fit (sample extraction included).
    pub seconds: f64,
    /// Final weighted RMS residual, radiance units (RBF kinds: the greedy's last round).
    pub weighted_rms: f64,
    /// A baseline's final least-squares cost.
    pub final_cost: Option<f64>,
    /// Anything worth telling the user (fallbacks taken, settings adjusted).
    pub notes: Vec<String>,
}

impl FitReport {
    /// Record the rounds of the (last) greedy fit; `centres` is the model's total.
    pub fn set_rounds(&mut self, rounds: Vec<refshare_rbf::GreedyRound>, centres: usize) {
        self.centres = centres;
        self.weighted_rms = rounds.last().map_or(f64::NAN, |r| r.weighted_rms);
        self.rounds = rounds;
    }
}

/// Progress of a running fit.
#[derive(Clone, Debug, PartialEq)]
pub enum FitProgress {
    /// A new stage started (`"extracting samples"`, `"fitting spatial RBF"`...).
    Stage(String),
    /// A greedy round finished.
    Round {
        /// Which RBF of the model (`"rbf"`, `"diffuse"`, `"specular"`...).
        part: String,
        /// Round number, from 0.
        round: usize,
        /// Centres after the round.
        centres: usize,
        /// Weighted RMS residual over all samples.
        weighted_rms: f64,
        /// Largest absolute weighted residual.
        max_abs: f64,
    },
    /// A baseline's optimizer iteration.
    Iteration {
        /// Iteration number.
        iteration: usize,
        /// Current cost.
        cost: f64,
    },
}

impl FitProgress {
    /// The progress event of a greedy round of the RBF named `part`.
    pub fn round(part: &str, r: &refshare_rbf::GreedyRound) -> FitProgress {
        FitProgress::Round {
            part: part.to_string(),
            round: r.round,
            centres: r.centres,
            weighted_rms: r.weighted_rms,
            max_abs: r.max_abs,
        }
    }
}

/// A fitted model that can be saved: a [`Reflectance`] that knows its kind and its file.
pub trait SavedModel: Reflectance {
    /// The kind.
    fn kind(&self) -> ModelKind;
    /// The model file (provenance left empty; the registry's `save_model` fills it in).
    fn to_file(&self) -> ModelFile;
}

/// Fits a model of any kind (what the registry hands a combinator for its parts).
pub type SubFitter<'a> = &'a dyn Fn(
    &SampleSet,
    &FitSettings,
    &mut FitReport,
    &mut dyn FnMut(&FitProgress),
) -> Result<Box<dyn SavedModel>>;

/// Loads a model of any kind from a model file (what the registry hands a combinator).
pub type SubLoader<'a> = &'a dyn Fn(&ModelFile) -> Result<Box<dyn SavedModel>>;

/// What a kind's fit gets besides the samples and its settings.
pub struct FitContext<'a> {
    /// Seed of every random choice.
    pub seed: u64,
    /// The report to fill in (samples are already recorded).
    pub report: &'a mut FitReport,
    /// Progress events.
    pub progress: &'a mut dyn FnMut(&FitProgress),
    /// Fits a part of another kind (combinators).
    pub sub_fit: SubFitter<'a>,
}

/// One model kind: its settings, its fit and its reader. Implemented by a marker type in the
/// kind's own file and listed once in [`kinds`](crate::kinds).
pub trait Kind {
    /// The kind this implements.
    const KIND: ModelKind;
    /// Its settings: a serde struct with `#[serde(default, deny_unknown_fields)]`, whose field
    /// names are the command-line flags without `--` (`m_xy` is `--m-xy`).
    type Settings: Serialize + DeserializeOwned + Default + Clone + std::fmt::Debug;

    /// Centres of the largest dense RBF solve the fit makes (0 for none), for the memory check.
    fn dense_centres(_settings: &Self::Settings) -> usize {
        0
    }

    /// Whether models of this kind render cast shadows (from the capture's height field), and so
    /// are fitted, by default, without the samples in cast shadow. `ask` answers the same for any
    /// settings (the registry's answer): a combinator asks it of the kind it combines, so that no
    /// kind's file names the kinds that cast shadows.
    fn predicts_cast_shadows(
        _settings: &Self::Settings,
        _ask: &dyn Fn(&FitSettings) -> Result<bool>,
    ) -> Result<bool> {
        Ok(false)
    }

    /// Fit from the capture itself, where it holds what samples do not carry (the dichromatic
    /// kind reads a capture's cross-polarized pairs); `None`, the default: extract the samples
    /// and [`Kind::fit`] them.
    fn fit_capture(
        _capture: &refshare_capture::Capture,
        _inputs: &[usize],
        _settings: &FitSettings,
        _progress: &mut dyn FnMut(&FitProgress),
    ) -> Option<Result<(Box<dyn SavedModel>, FitReport)>> {
        None
    }

    /// Fit to the samples.
    fn fit(
        samples: &SampleSet,
        settings: &Self::Settings,
        ctx: &mut FitContext<'_>,
    ) -> Result<Box<dyn SavedModel>>;

    /// Rebuild from a model file of this kind (errors name the file).
    fn load(file: &ModelFile, load_sub: SubLoader<'_>) -> Result<Box<dyn SavedModel>>;

    /// Its GPU form ([`crate::gpu`]): how a model file of this kind is drawn by the viewer's
    /// shaders, or `None` for a kind the viewer does not draw. No default: every kind decides.
    const GPU_FORM: Option<crate::gpu::GpuRecipeFn>;
}

/// The setting names of kind `K` (the fields of its settings type).
pub fn setting_names<K: Kind>() -> Vec<String> {
    match serde_json::to_value(K::Settings::default()) {
        Ok(Value::Object(map)) => map.keys().cloned().collect(),
        _ => Vec::new(),
    }
}

/// `params` checked against kind `K` and filled in with its defaults. A name `K` does not have
/// is an error naming the setting and the kind's own settings; a value of the wrong type names
/// the setting. (Setting names, not command-line flags: Python users see these too.)
pub fn resolve<K: Kind>(params: &Map<String, Value>) -> Result<K::Settings> {
    let names = setting_names::<K>();
    if let Some(bad) = params.keys().find(|k| !names.contains(k)) {
        let own = if names.is_empty() { "none".to_string() } else { names.join(", ") };
        return Err(Error::invalid(
            format!("setting `{bad}`"),
            format!("does not apply to model `{}` (its settings: {own})", K::KIND),
        ));
    }
    let defaults = match serde_json::to_value(K::Settings::default()) {
        Ok(Value::Object(map)) => map,
        _ => Map::new(),
    };
    let with = |keys: &mut dyn Iterator<Item = (&String, &Value)>| {
        let mut full = defaults.clone();
        full.extend(keys.map(|(k, v)| (k.clone(), v.clone())));
        serde_json::from_value::<K::Settings>(Value::Object(full))
    };
    with(&mut params.iter()).map_err(|e| {
        // serde does not say which field had the wrong type: try them one at a time.
        let field = params
            .iter()
            .find(|kv| with(&mut std::iter::once(*kv)).is_err())
            .map(|(k, _)| format!("setting `{k}`"));
        Error::invalid(field.unwrap_or_else(|| format!("settings of model `{}`", K::KIND)), e.to_string())
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_unknown_names_suggest() {
        for &k in ModelKind::ALL {
            assert_eq!(ModelKind::from_name(k.name()).unwrap(), k);
        }
        assert_eq!(ModelKind::from_name("Spatial").unwrap(), ModelKind::Spatial);
        let e = ModelKind::from_name("spatail").unwrap_err().to_string();
        assert!(e.contains("did you mean `spatial`"), "{e}");
        let e = ModelKind::from_name("cook_torrance").unwrap_err();
        assert!(e.to_string().contains("cook-torrance"), "{e}");
    }

    #[test]
    fn edit_distance_closed_forms() {
        assert_eq!(edit_distance("", "abc"), 3);
        assert_eq!(edit_distance("kitten", "sitting"), 3);
        assert_eq!(edit_distance("same", "same"), 0);
        assert_eq!(did_you_mean("zzzzzz", &["spatial"]), "");
    }
}
