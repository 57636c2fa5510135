//! Regions: a label map over surface coordinates and one model per label (docs/method.md §1: "sharp
//! changes in the shape of the BRDF (two materials) are handled by a region map").
//!
//! Each region is fitted from its own samples only, with any model kind (the sub-models are
//! ordinary [`SavedModel`]s). A query is answered by the model of the label at its surface point
//! (nearest texel, same convention as [`AlbedoMap`](super::albedo::AlbedoMap)); a label with no
//! model (no samples in it) falls back to the model of the largest region.
//!
//! File layout: kind `regions`; tensor `labels` (u8 `[H, W]`); every sub-model's tensors under
//! the prefix `region<L>/`; `meta.regions` lists `{label, kind, meta, samples}` per region.

use crate::fitting::{
    FitContext, FitProgress, FitReport, FitSettings, Kind, ModelKind, SavedModel, SubFitter, SubLoader,
};
use crate::gpu::{GpuRecipe, GpuRecipeFn};
use crate::model_file::ModelFile;
use crate::samples::SampleSet;
use crate::texture::{Grid, TexelMap};
use refshare_core::{Error, Reflectance, Result, ShadingPoint};
use serde::{Deserialize, Serialize};
use serde_json::{Map, Value};
use std::path::PathBuf;

/// A region label per texel.
pub type LabelMap = TexelMap<u8>;

/// A label map and one model per label.
pub struct RegionsModel {
    /// Label per texel.
    pub labels: LabelMap,
    /// `(label, model, samples it was fitted to)`.
    pub regions: Vec<(u8, Box<dyn SavedModel>, usize)>,
    /// Index into `regions` per label value (fallback: the largest region).
    lookup: [usize; 256],
}

/// The settings of the kind `regions`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RegionsParams {
    /// The label map: an 8-bit grey PNG with one label per pixel of the capture. `None`: the
    /// materials are found by clustering ([`crate::segment`]).
    pub labels: Option<PathBuf>,
    /// Without a label map: the number of materials to cluster into.
    pub segments: usize,
    /// The kind fitted in each region.
    pub region_model: ModelKind,
    /// That kind's settings (as [`FitSettings::params`]).
    pub region_settings: Map<String, Value>,
    /// Regions with fewer samples get no model of their own (they use the largest region's).
    pub min_samples: usize,
}

impl Default for RegionsParams {
    fn default() -> Self {
        RegionsParams {
            labels: None,
            segments: 2,
            region_model: ModelKind::DiffuseBase,
            region_settings: Map::new(),
            min_samples: 200,
        }
    }
}

impl RegionsModel {
    fn new(labels: LabelMap, regions: Vec<(u8, Box<dyn SavedModel>, usize)>) -> Self {
        let largest = (0..regions.len()).max_by_key(|&i| (regions[i].2, std::cmp::Reverse(i))).unwrap_or(0);
        let mut lookup = [largest; 256];
        for (i, (label, _, _)) in regions.iter().enumerate() {
            lookup[*label as usize] = i;
        }
        RegionsModel { labels, regions, lookup }
    }

    /// The index into [`RegionsModel::regions`] of the model that answers at `xy` (the label's,
    /// or the largest region's for a label without one).
    pub fn region_at(&self, xy: [f64; 2]) -> usize {
        self.lookup[self.labels.lookup(xy) as usize]
    }

    /// Fit one model of `settings.kind` per label with `fit_one`; `labels` must have the
    /// samples' grid. Regions with fewer than `min_samples` samples get no model of their own.
    pub fn fit(
        samples: &SampleSet,
        labels: &LabelMap,
        settings: &FitSettings,
        min_samples: usize,
        fit_one: SubFitter<'_>,
        progress: &mut dyn FnMut(&FitProgress),
    ) -> Result<(RegionsModel, FitReport)> {
        if labels.grid != samples.grid {
            return Err(Error::invalid(
                "region labels",
                format!(
                    "the label map is {}x{}, the capture {}x{}",
                    labels.grid.width, labels.grid.height, samples.grid.width, samples.grid.height
                ),
            ));
        }
        let texel: Vec<u8> =
            samples.xy.iter().map(|xy| labels.lookup([xy[0] as f64, xy[1] as f64])).collect();
        let mut present = [0usize; 256];
        for &l in &texel {
            present[l as usize] += 1;
        }
        let mut report = FitReport { samples: samples.report, ..FitReport::default() };
        let mut regions = Vec::new();
        for label in (0..=255u8).filter(|&l| present[l as usize] > 0) {
            let count = present[label as usize];
            if count < min_samples {
                report
                    .notes
                    .push(format!("region {label}: {count} samples, too few; uses the largest region"));
                continue;
            }
            progress(&FitProgress::Stage(format!("region {label}: {count} samples")));
            let sub = samples.select(|i| texel[i] == label);
            let mut sub_report = FitReport::default();
            let model = fit_one(&sub, settings, &mut sub_report, progress)?;
            report.centres += sub_report.centres;
            report.rounds = sub_report.rounds;
            report.weighted_rms = sub_report.weighted_rms;
            report.notes.extend(sub_report.notes.into_iter().map(|n| format!("region {label}: {n}")));
            regions.push((label, model, count));
        }
        if regions.is_empty() {
            return Err(Error::numerical("regions fit", format!("no region has {min_samples} samples")));
        }
        Ok((RegionsModel::new(labels.clone(), regions), report))
    }

    /// The model file (module docs).
    pub fn to_file(&self) -> ModelFile {
        let mut list = Vec::new();
        let mut f = ModelFile::new("regions", serde_json::Value::Null);
        let Grid { width, height } = self.labels.grid;
        f.put_u8(
            "labels",
            &[height, width],
            self.labels.texels.clone(),
            "region label per texel, row 0 at y = 1",
        );
        for (label, model, count) in &self.regions {
            let sub = model.to_file();
            list.push(
                serde_json::json!({"label": label, "kind": sub.kind, "meta": sub.meta, "samples": count}),
            );
            f.nest(&format!("region{label}/"), sub);
        }
        f.meta = serde_json::json!({ "regions": list });
        f
    }

    /// Read a model file written by [`RegionsModel::to_file`], each region's model by `load_one`.
    pub fn from_file(file: &ModelFile, load_one: SubLoader<'_>) -> Result<RegionsModel> {
        let (shape, labels) = file.get_u8("labels", &[None, None])?;
        let bad = |what: &str| Error::format(&file.path, format!("regions model: {what}"));
        let list =
            file.meta.get("regions").and_then(|r| r.as_array()).ok_or_else(|| bad("no meta.regions list"))?;
        let mut regions = Vec::new();
        for entry in list {
            let label = entry
                .get("label")
                .and_then(|l| l.as_u64())
                .filter(|&l| l < 256)
                .ok_or_else(|| bad("bad label"))? as u8;
            let kind =
                entry.get("kind").and_then(|k| k.as_str()).ok_or_else(|| bad("region without kind"))?;
            let count = entry.get("samples").and_then(|c| c.as_u64()).unwrap_or(0) as usize;
            let prefix = format!("region{label}/");
            let sub = file.part(&prefix, kind, entry.get("meta").cloned().unwrap_or_default());
            if ModelKind::from_name(kind).is_err() {
                return Err(bad(&format!("region {label} has unknown kind `{kind}`")));
            }
            regions.push((label, load_one(&sub)?, count));
        }
        if regions.is_empty() || shape[0] == 0 || shape[1] == 0 {
            return Err(bad("no regions"));
        }
        let grid = Grid { width: shape[1], height: shape[0] };
        Ok(RegionsModel::new(LabelMap { grid, texels: labels }, regions))
    }
}

impl Reflectance for RegionsModel {
    fn name(&self) -> String {
        let parts: Vec<String> = self.regions.iter().map(|(l, m, _)| format!("{l}: {}", m.name())).collect();
        format!("regions({})", parts.join("; "))
    }

    fn eval_batch(&self, queries: &[ShadingPoint], out: &mut [[f32; 3]]) {
        let which: Vec<usize> = queries.iter().map(|q| self.region_at(q.xy)).collect();
        let mut sub_q = Vec::new();
        let mut sub_out = Vec::new();
        for (r, (_, model, _)) in self.regions.iter().enumerate() {
            sub_q.clear();
            sub_q.extend(queries.iter().zip(&which).filter(|(_, &w)| w == r).map(|(q, _)| *q));
            if sub_q.is_empty() {
                continue;
            }
            sub_out.clear();
            sub_out.resize(sub_q.len(), [0.0f32; 3]);
            model.eval_batch(&sub_q, &mut sub_out);
            let mut it = sub_out.iter();
            for (o, _) in out.iter_mut().zip(&which).filter(|(_, &w)| w == r) {
                *o = *it.next().expect("one output per selected query");
            }
        }
    }

    fn has_ambient(&self) -> bool {
        self.regions.iter().any(|(_, m, _)| m.has_ambient())
    }

    fn ambient_at(&self, xy: [f64; 2]) -> [f32; 3] {
        let (_, model, _) = &self.regions[self.region_at(xy)];
        model.ambient_at(xy)
    }

    fn casts_shadows(&self) -> bool {
        self.regions.iter().any(|(_, m, _)| m.casts_shadows())
    }
}

impl SavedModel for RegionsModel {
    fn kind(&self) -> ModelKind {
        ModelKind::Regions
    }
    fn to_file(&self) -> ModelFile {
        RegionsModel::to_file(self)
    }
}

/// A label map PNG that must have the capture's size.
fn read_label_map(path: &std::path::Path, grid: Grid) -> Result<LabelMap> {
    let (width, height, texels) = refshare_capture::image_io::read_labels(path)?;
    let labels = LabelMap { grid: Grid::new(width, height, "region labels")?, texels };
    if labels.grid != grid {
        return Err(Error::invalid(
            path.display().to_string(),
            format!("the label map is {width}x{height}, the capture {}x{}", grid.width, grid.height),
        ));
    }
    Ok(labels)
}

/// The kind `regions`: a combinator over the kind `region_model`.
pub struct RegionsKind;

crate::fitting::register_kind! {
    /// A label map with one model per region.
    Regions "regions" Combinator RegionsKind
}

impl Kind for RegionsKind {
    const KIND: ModelKind = ModelKind::Regions;
    type Settings = RegionsParams;
    const GPU_FORM: Option<GpuRecipeFn> = Some(|_, _| Ok(GpuRecipe::Regions));

    fn predicts_cast_shadows(
        settings: &RegionsParams,
        ask: &dyn Fn(&FitSettings) -> Result<bool>,
    ) -> Result<bool> {
        // The region model decides, with the settings each region is fitted with.
        let mut region = FitSettings::new(settings.region_model);
        region.params = settings.region_settings.clone();
        ask(&region)
    }

    fn fit(
        samples: &SampleSet,
        settings: &RegionsParams,
        ctx: &mut FitContext<'_>,
    ) -> Result<Box<dyn SavedModel>> {
        if settings.region_model == ModelKind::Regions {
            return Err(Error::invalid(
                "region_model",
                "regions cannot nest: choose the kind fitted in each region",
            ));
        }
        if settings.labels.is_none() && !(1..=255).contains(&settings.segments) {
            return Err(Error::invalid("segments", format!("{} must be 1 to 255", settings.segments)));
        }
        let labels = match &settings.labels {
            Some(path) => read_label_map(path, samples.grid)?,
            None => {
                (ctx.progress)(&FitProgress::Stage(format!(
                    "segmenting into {} materials",
                    settings.segments
                )));
                crate::segment::segment(samples, settings.segments, ctx.seed)
            }
        };
        let sub = FitSettings {
            kind: settings.region_model,
            params: settings.region_settings.clone(),
            ..FitSettings::new(settings.region_model).seeded(ctx.seed)
        };
        let (m, report) =
            RegionsModel::fit(samples, &labels, &sub, settings.min_samples, ctx.sub_fit, &mut *ctx.progress)?;
        ctx.report.centres = report.centres;
        ctx.report.rounds = report.rounds;
        ctx.report.weighted_rms = report.weighted_rms;
        ctx.report.notes.extend(report.notes);
        Ok(Box::new(m))
    }
    fn load(file: &ModelFile, load_sub: SubLoader<'_>) -> Result<Box<dyn SavedModel>> {
        Ok(Box::new(RegionsModel::from_file(file, load_sub)?))
    }
}
