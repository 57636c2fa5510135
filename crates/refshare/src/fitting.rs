//! The shared vocabulary of fitting: what a model kind is ([`ModelKind`], [`Kind`]), how a fit
//! is asked for ([`FitSettings`]), what it reports ([`FitReport`], [`FitProgress`]) and what it
//! returns ([`SavedModel`]). A leaf: it knows samples and model files, and no model.
//!
//! A kind is one file that implements [`Kind`] for a marker type and registers it
//! (`register_kind!`), plus the `mod` line that compiles that file. Its settings are a serde
//! struct: [`FitSettings::params`] holds only the fields a caller set, by name, and the registry
//! rejects a name the kind does not have (so `--lobes` given to `spatial` is an error, not
//! silently ignored) before filling in defaults.

use crate::model_file::ModelFile;
use crate::samples::{SampleOptions, SampleReport, SampleSet};
use refshare_core::{Error, Reflectance, Result};
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use serde_json::{Map, Value};

/// What a kind is, for listings and for the checks that only concern RBF fits.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Family {
    /// A reflectance-sharing estimator (one or more RBF fits).
    Sharing,
    /// A model that combines models of other kinds (regions).
    Combinator,
    /// A baseline reflectance sharing is judged against.
    Baseline,
}

/// A model kind: every kind refshare can fit, save and load, by its name (`"single-image"`...).
///
/// Each kind registers itself in its own file with `register_kind!`, which also names it here
/// as an associated constant (`ModelKind::Spatial`). So this vocabulary module knows no kind,
/// and a kind is its file plus its `mod` line: nothing else lists it.
#[derive(Clone, Copy, PartialEq, Eq, Hash)]
pub struct ModelKind(&'static str);

/// What the registry knows of one kind: its name, family and summary, and its [`Kind`] impl's
/// functions with the settings type erased. Made by `register_kind!` only.
pub struct KindEntry {
    /// The kind.
    pub kind: ModelKind,
    /// Sharing estimator, combinator or baseline.
    pub family: Family,
    /// What it is, for listings (the CLI's `--model` values); the doc comment of its constant.
    pub summary: &'static str,
    /// Its [`Kind`] impl, behind fixed signatures.
    pub ops: KindOps,
}

/// A [`Kind`] impl's functions with its settings type erased (settings as JSON `params`), so
/// that the registry can hold every kind in one table. Built by [`KindOps::of`].
pub struct KindOps {
    /// [`Kind::KIND`].
    pub kind: ModelKind,
    /// [`Kind::dense_centres`] of the resolved params.
    pub dense_centres: fn(&Params) -> Result<usize>,
    /// [`Kind::fit`] with the params resolved.
    pub fit: fn(&SampleSet, &Params, &mut FitContext<'_>) -> Result<Box<dyn SavedModel>>,
    /// [`Kind::fit_capture`].
    pub fit_capture: FitCaptureFn,
    /// [`Kind::load`].
    pub load: fn(&ModelFile, SubLoader<'_>) -> Result<Box<dyn SavedModel>>,
    /// [`Kind::GPU_FORM`].
    pub gpu_form: Option<crate::gpu::GpuRecipeFn>,
    /// [`setting_names`].
    pub setting_names: fn() -> Vec<String>,
    /// [`Kind::predicts_cast_shadows`] of the resolved params.
    pub predicts_cast_shadows: fn(&Params, AskCastShadows<'_>) -> Result<bool>,
    /// The params resolved ([`resolve`]), as JSON.
    pub resolved_settings: fn(&Params) -> Result<Value>,
}

/// A kind's settings as given, by name ([`FitSettings::params`]).
pub type Params = Map<String, Value>;

/// Whether any settings fit a model that casts shadows (the registry's answer, handed to
/// [`Kind::predicts_cast_shadows`]).
pub type AskCastShadows<'a> = &'a dyn Fn(&FitSettings) -> Result<bool>;

/// [`Kind::fit_capture`]'s signature.
pub type FitCaptureFn = fn(
    &refshare_capture::Capture,
    &[usize],
    &FitSettings,
    &mut dyn FnMut(&FitProgress),
) -> Option<Result<(Box<dyn SavedModel>, FitReport)>>;

impl KindOps {
    /// The functions of kind `K`.
    pub const fn of<K: Kind>() -> KindOps {
        KindOps {
            kind: K::KIND,
            dense_centres: |params| Ok(K::dense_centres(&resolve::<K>(params)?)),
            fit: |samples, params, ctx| K::fit(samples, &resolve::<K>(params)?, ctx),
            fit_capture: K::fit_capture,
            load: K::load,
            gpu_form: K::GPU_FORM,
            setting_names: setting_names::<K>,
            predicts_cast_shadows: |params, ask| K::predicts_cast_shadows(&resolve::<K>(params)?, ask),
            resolved_settings: |params| {
                serde_json::to_value(resolve::<K>(params)?)
                    .map_err(|e| Error::invalid("settings", e.to_string()))
            },
        }
    }
}

/// Every registered kind, in the linker's order (see [`ModelKind::all`] for a stable one).
#[linkme::distributed_slice]
pub(crate) static KINDS: [KindEntry];

/// Registers a model kind, in the kind's own file: names it `ModelKind::$variant`, and adds its
/// [`Kind`] impl `$imp` to the registry's table.
///
/// ```text
/// register_kind! {
///     /// What it is, in a line or two (the CLI lists it).
///     Spatial "spatial" Sharing SpatialKind
/// }
/// ```
macro_rules! register_kind {
    ($(#[doc = $doc:literal])+ $variant:ident $name:literal $family:ident $imp:ty) => {
        impl $crate::fitting::ModelKind {
            $(#[doc = $doc])+
            #[allow(non_upper_case_globals)]
            pub const $variant: $crate::fitting::ModelKind = $crate::fitting::ModelKind::named($name);
        }
        const _: () = {
            #[linkme::distributed_slice($crate::fitting::KINDS)]
            static ENTRY: $crate::fitting::KindEntry = $crate::fitting::KindEntry {
                kind: $crate::fitting::ModelKind::$variant,
                family: $crate::fitting::Family::$family,
                summary: concat!($($doc),+),
                ops: $crate::fitting::KindOps::of::<$imp>(),
            };
        };
    };
}
pub(crate) use register_kind;

impl ModelKind {
    /// The kind called `name` (for `register_kind!`; elsewhere use the constants or
    /// [`ModelKind::from_name`], which checks the name).
    pub(crate) const fn named(name: &'static str) -> ModelKind {
        ModelKind(name)
    }

    /// Every kind: sharing estimators, then combinators, then baselines, each by name.
    pub fn all() -> &'static [ModelKind] {
        static ALL: std::sync::LazyLock<Vec<ModelKind>> = std::sync::LazyLock::new(|| {
            let mut entries: Vec<&KindEntry> = KINDS.iter().collect();
            entries.sort_by_key(|e| (e.family, e.kind.0));
            entries.iter().map(|e| e.kind).collect()
        });
        &ALL
    }

    /// The kind's registry entry. Every `ModelKind` comes from a registration (its constant) or
    /// from [`ModelKind::from_name`], so the entry exists.
    pub fn entry(self) -> &'static KindEntry {
        KINDS.iter().find(|e| e.kind == self).expect("every ModelKind is registered")
    }

    /// The name used on the command line and in model files (`"single-image"`...).
    pub fn name(self) -> &'static str {
        self.0
    }

    /// Sharing estimator, combinator or baseline.
    pub fn family(self) -> Family {
        self.entry().family
    }

    /// Parse [`ModelKind::name`] (any case); an unknown name is an error listing the known ones
    /// and the nearest.
    pub fn from_name(name: &str) -> Result<ModelKind> {
        let wanted = name.trim().to_ascii_lowercase();
        ModelKind::all().iter().copied().find(|k| k.name() == wanted).ok_or_else(|| {
            let names: Vec<&str> = ModelKind::all().iter().map(|k| k.name()).collect();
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

impl std::fmt::Debug for ModelKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "ModelKind({})", self.0)
    }
}

impl Serialize for ModelKind {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> std::result::Result<S::Ok, S::Error> {
        serializer.serialize_str(self.0)
    }
}

impl<'de> Deserialize<'de> for ModelKind {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> std::result::Result<Self, D::Error> {
        let name = String::deserialize(deserializer)?;
        ModelKind::from_name(&name).map_err(serde::de::Error::custom)
    }
}

#[cfg(feature = "clap")]
impl clap::ValueEnum for ModelKind {
    fn value_variants<'a>() -> &'a [Self] {
        ModelKind::all()
    }

    fn to_possible_value(&self) -> Option<clap::builder::PossibleValue> {
        Some(
            clap::builder::PossibleValue::new(self.0).help(self.entry().summary.trim().trim_end_matches('.')),
        )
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
/// kind's own file, which registers it with `register_kind!`.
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
        for &k in ModelKind::all() {
            assert_eq!(ModelKind::from_name(k.name()).unwrap(), k);
        }
        assert_eq!(ModelKind::from_name("Spatial").unwrap(), ModelKind::Spatial);
        let e = ModelKind::from_name("spatail").unwrap_err().to_string();
        assert!(e.contains("did you mean `spatial`"), "{e}");
        let e = ModelKind::from_name("cook_torrance").unwrap_err();
        assert!(e.to_string().contains("cook-torrance"), "{e}");
    }

    #[test]
    fn every_kind_is_registered_once_under_the_name_its_impl_gives() {
        let names: Vec<&str> = ModelKind::all().iter().map(|k| k.name()).collect();
        let unique: std::collections::HashSet<&&str> = names.iter().collect();
        assert_eq!(unique.len(), KINDS.len(), "{names:?}");
        for entry in KINDS.iter() {
            assert_eq!(
                entry.ops.kind, entry.kind,
                "registered as {}, its Kind impl says {}",
                entry.kind, entry.ops.kind
            );
            assert!(!entry.summary.trim().is_empty(), "{}", entry.kind);
        }
        let families: Vec<Family> = ModelKind::all().iter().map(|k| k.family()).collect();
        assert!(families.is_sorted(), "{names:?}");
    }

    #[test]
    fn edit_distance_closed_forms() {
        assert_eq!(edit_distance("", "abc"), 3);
        assert_eq!(edit_distance("kitten", "sitting"), 3);
        assert_eq!(edit_distance("same", "same"), 0);
        assert_eq!(did_you_mean("zzzzzz", &["spatial"]), "");
    }
}
