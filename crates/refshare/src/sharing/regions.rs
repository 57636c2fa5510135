//! Regions: a label map over surface coordinates and one model per label (DESIGN.md §1: "sharp
//! changes in the shape of the BRDF (two materials) are handled by a region map").
//!
//! Each region is fitted from its own samples only, with any model kind (the sub-models are
//! ordinary [`SavedModel`]s). A query is answered by the model of the label at its surface point
//! (nearest texel, same convention as [`AlbedoMap`](super::albedo::AlbedoMap)); a label with no
//! model (no samples in it) falls back to the model of the largest region.
//!
//! File layout: kind `regions`; tensor `labels` (u8 `[H, W]`); every sub-model's tensors under
//! the prefix `region<L>/`; `meta.regions` lists `{label, kind, meta, samples}` per region.

use crate::model_file::{ModelFile, Provenance};
use crate::registry::{self, FitProgress, FitReport, FitSettings, ModelKind, SavedModel};
use crate::samples::SampleSet;
use refshare_core::{Error, Reflectance, Result, ShadingPoint};

/// A label map and one model per label.
pub struct RegionsModel {
    /// Map width in texels.
    pub width: usize,
    /// Map height in texels.
    pub height: usize,
    /// Label per texel, row-major, row 0 at `y = 1`.
    pub labels: Vec<u8>,
    /// `(label, model, samples it was fitted to)`.
    pub regions: Vec<(u8, Box<dyn SavedModel>, usize)>,
    /// Index into `regions` per label value (fallback: the largest region).
    lookup: [usize; 256],
}

fn texel_of(width: usize, height: usize, xy: [f64; 2]) -> usize {
    let col = ((xy[0] * width as f64).floor().max(0.0) as usize).min(width - 1);
    let row = (((1.0 - xy[1]) * height as f64).floor().max(0.0) as usize).min(height - 1);
    row * width + col
}

impl RegionsModel {
    fn new(
        width: usize,
        height: usize,
        labels: Vec<u8>,
        regions: Vec<(u8, Box<dyn SavedModel>, usize)>,
    ) -> Self {
        let largest = (0..regions.len()).max_by_key(|&i| (regions[i].2, std::cmp::Reverse(i))).unwrap_or(0);
        let mut lookup = [largest; 256];
        for (i, (label, _, _)) in regions.iter().enumerate() {
            lookup[*label as usize] = i;
        }
        RegionsModel { width, height, labels, regions, lookup }
    }

    /// Fit one model of `settings.kind` per label. `labels` is `width × height` (the capture's
    /// pixel grid); regions with fewer than `min_samples` samples get no model of their own.
    pub fn fit(
        samples: &SampleSet,
        width: usize,
        height: usize,
        labels: &[u8],
        settings: &FitSettings,
        min_samples: usize,
        progress: &mut dyn FnMut(&FitProgress),
    ) -> Result<(RegionsModel, FitReport)> {
        if labels.len() != width * height || width == 0 {
            return Err(Error::invalid(
                "region labels",
                format!("{} labels for a {width}x{height} map", labels.len()),
            ));
        }
        let texel: Vec<u8> = samples
            .xy
            .iter()
            .map(|xy| labels[texel_of(width, height, [xy[0] as f64, xy[1] as f64])])
            .collect();
        let mut present = [0usize; 256];
        for &l in &texel {
            present[l as usize] += 1;
        }
        let mut report = FitReport { samples: samples.report, ..FitReport::default() };
        let mut regions = Vec::new();
        for label in 0..=255u8 {
            let count = present[label as usize];
            if count == 0 {
                continue;
            }
            if count < min_samples {
                report
                    .notes
                    .push(format!("region {label}: {count} samples, too few; uses the largest region"));
                continue;
            }
            progress(&FitProgress::Stage(format!("region {label}: {count} samples")));
            let sub = samples.select(|i| texel[i] == label);
            let mut sub_report = FitReport::default();
            let model = registry::fit_samples(&sub, width, height, settings, &mut sub_report, progress)?;
            report.centres += sub_report.centres;
            report.rounds = sub_report.rounds;
            report.weighted_rms = sub_report.weighted_rms;
            report.notes.extend(sub_report.notes.into_iter().map(|n| format!("region {label}: {n}")));
            regions.push((label, model, count));
        }
        if regions.is_empty() {
            return Err(Error::numerical("regions fit", format!("no region has {min_samples} samples")));
        }
        Ok((RegionsModel::new(width, height, labels.to_vec(), regions), report))
    }

    /// The model file (module docs).
    pub fn to_file(&self) -> ModelFile {
        let mut list = Vec::new();
        let mut f = ModelFile::new("regions", serde_json::Value::Null);
        f.put_u8(
            "labels",
            &[self.height, self.width],
            self.labels.clone(),
            "region label per texel, row 0 at y = 1",
        );
        for (label, model, count) in &self.regions {
            let sub = model.to_file();
            for (name, t) in sub.tensors {
                f.put(&format!("region{label}/{name}"), &t.shape, t.data, &t.meaning);
            }
            list.push(
                serde_json::json!({"label": label, "kind": sub.kind, "meta": sub.meta, "samples": count}),
            );
        }
        f.meta = serde_json::json!({ "regions": list });
        f
    }

    /// Read a model file written by [`RegionsModel::to_file`].
    pub fn from_file(file: &ModelFile) -> Result<RegionsModel> {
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
            let mut sub = ModelFile::new(kind, entry.get("meta").cloned().unwrap_or_default());
            sub.path = file.path.clone();
            sub.provenance = Provenance::default();
            for (name, t) in file.tensors.iter().filter_map(|(n, t)| n.strip_prefix(&prefix).map(|s| (s, t)))
            {
                sub.tensors.insert(name.to_string(), t.clone());
            }
            if ModelKind::from_name(kind).is_err() {
                return Err(bad(&format!("region {label} has unknown kind `{kind}`")));
            }
            regions.push((label, registry::model_from_file(&sub)?, count));
        }
        if regions.is_empty() || shape[0] == 0 || shape[1] == 0 {
            return Err(bad("no regions"));
        }
        Ok(RegionsModel::new(shape[1], shape[0], labels, regions))
    }
}

impl Reflectance for RegionsModel {
    fn name(&self) -> String {
        let parts: Vec<String> = self.regions.iter().map(|(l, m, _)| format!("{l}: {}", m.name())).collect();
        format!("regions({})", parts.join("; "))
    }

    fn eval_batch(&self, queries: &[ShadingPoint], out: &mut [[f32; 3]]) {
        let which: Vec<usize> = queries
            .iter()
            .map(|q| self.lookup[self.labels[texel_of(self.width, self.height, q.xy)] as usize])
            .collect();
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
}
