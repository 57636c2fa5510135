//! The model file: one versioned, documented file per fitted model, readable outside Rust.
//!
//! The container is [safetensors](https://github.com/huggingface/safetensors): an 8-byte
//! little-endian header length, a JSON header, then the raw little-endian tensor bytes. Python reads
//! it with `safetensors.numpy.load_file` (tensors) and `json.loads` of the header's metadata.
//! The header's `__metadata__` map holds one key, `"refshare"`, whose value is a JSON document:
//!
//! ```json
//! { "format": "refshare-model", "version": 1, "kind": "spatial",
//!   "meta": { ...model-specific settings: domain, metric, m_xy, m_w, smoothing, centres... },
//!   "provenance": { "capture": ..., "inputs": [...], "settings": {...}, "seed": 7,
//!                   "refshare_version": "0.1.0", "command": "...", "date": "" },
//!   "tensors": { "rbf.centres": "what this tensor means", ... } }
//! ```
//!
//! Why safetensors: it is a tiny, well-specified format with readers in every language people in
//! appearance capture use, it holds f64 exactly, and it cannot execute code (unlike pickle).
//! The full layout, with a numpy evaluator, is in `docs/model-format.md`.
//!
//! Errors: a truncated file, a file that is not safetensors, a safetensors file without our
//! metadata, or a newer format version are [`Error::format`] naming the file. Writes are atomic
//! (temporary file in the same folder, then rename), so a crash never leaves half a model.

use crate::{Error, Result};
use safetensors::{Dtype, SafeTensors};
use serde::{Deserialize, Serialize};
use serde_json::Value;
use std::borrow::Cow;
use std::collections::{BTreeMap, HashMap};
use std::io::Write;
use std::path::{Path, PathBuf};

/// The `format` field of every refshare model file.
pub const FORMAT_NAME: &str = "refshare-model";
/// The newest format version this build writes and reads.
pub const FORMAT_VERSION: u64 = 1;
/// The key of the safetensors `__metadata__` map that holds refshare's JSON document.
pub const METADATA_KEY: &str = "refshare";

/// Where a model came from: enough to reproduce it and to know which images were its inputs.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Provenance {
    /// The capture it was fitted to (directory, as given on the command line).
    pub capture: String,
    /// Names of the input images (the eval command treats every other image as a test image).
    pub inputs: Vec<String>,
    /// `[width, height]` of the capture's pixel grid (a model's per-point maps are over it).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub capture_size: Option<[usize; 2]>,
    /// The fit settings, as JSON (kind, centres, metric, smoothing, sample options...).
    pub settings: Value,
    /// The random seed of the fit.
    pub seed: u64,
    /// `refshare` version that wrote the file.
    pub refshare_version: String,
    /// The command line that produced the model, if any.
    #[serde(default)]
    pub command: String,
    /// When it was written (UTC, RFC 3339-like); empty unless requested with the environment
    /// variable [`RECORD_DATE_ENV`]`=1`, so that refitting gives a bit-identical file.
    #[serde(default)]
    pub date: String,
    /// What `--model auto` tried, screened and chose, when it chose the model (its report as
    /// JSON, with the printed table under `lines`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub auto: Option<Value>,
}

/// Set this environment variable to `1` to record the wall-clock time in [`Provenance::date`].
/// Off by default: a timestamp makes two fits of the same inputs differ byte for byte.
pub const RECORD_DATE_ENV: &str = "REFSHARE_RECORD_DATE";

impl Provenance {
    /// A provenance with this crate's version and the command line filled in, and the current UTC
    /// time only when [`RECORD_DATE_ENV`] is `1` (see [`Provenance::date`]).
    pub fn now(capture: impl Into<String>, inputs: Vec<String>, settings: Value, seed: u64) -> Provenance {
        Provenance {
            capture: capture.into(),
            inputs,
            capture_size: None,
            settings,
            seed,
            refshare_version: env!("CARGO_PKG_VERSION").to_string(),
            command: std::env::args().collect::<Vec<_>>().join(" "),
            date: if std::env::var(RECORD_DATE_ENV).is_ok_and(|v| v == "1") {
                utc_now()
            } else {
                String::new()
            },
            auto: None,
        }
    }
}

impl Provenance {
    /// With the capture's pixel grid recorded.
    pub fn of_size(self, width: usize, height: usize) -> Provenance {
        Provenance { capture_size: Some([width, height]), ..self }
    }

    /// The provenance with `auto`'s record (see [`Provenance::auto`]).
    pub fn with_auto(self, auto: Value) -> Provenance {
        Provenance { auto: Some(auto), ..self }
    }
}

/// The element data of one stored tensor.
#[derive(Clone, Debug, PartialEq)]
pub enum TensorData {
    /// 64-bit floats (RBF centres, weights, polynomials: fitted in f64 and kept exact).
    F64(Vec<f64>),
    /// 32-bit floats (albedo maps, baseline parameters).
    F32(Vec<f32>),
    /// Unsigned 32-bit integers (offsets of ragged tensors).
    U32(Vec<u32>),
    /// Bytes (region labels).
    U8(Vec<u8>),
}

impl TensorData {
    fn len(&self) -> usize {
        match self {
            TensorData::F64(v) => v.len(),
            TensorData::F32(v) => v.len(),
            TensorData::U32(v) => v.len(),
            TensorData::U8(v) => v.len(),
        }
    }
    fn dtype(&self) -> Dtype {
        match self {
            TensorData::F64(_) => Dtype::F64,
            TensorData::F32(_) => Dtype::F32,
            TensorData::U32(_) => Dtype::U32,
            TensorData::U8(_) => Dtype::U8,
        }
    }
    fn to_le_bytes(&self) -> Vec<u8> {
        match self {
            TensorData::F64(v) => v.iter().flat_map(|x| x.to_le_bytes()).collect(),
            TensorData::F32(v) => v.iter().flat_map(|x| x.to_le_bytes()).collect(),
            TensorData::U32(v) => v.iter().flat_map(|x| x.to_le_bytes()).collect(),
            TensorData::U8(v) => v.clone(),
        }
    }
}

/// One stored tensor: shape (row-major), data and a one-line meaning that goes into the metadata.
#[derive(Clone, Debug, PartialEq)]
pub struct Tensor {
    /// Shape, row-major (C order), as numpy reads it.
    pub shape: Vec<usize>,
    /// The elements.
    pub data: TensorData,
    /// What the tensor holds, for people reading the file elsewhere.
    pub meaning: String,
}

/// An in-memory model file: kind, model-specific metadata, provenance and named tensors.
#[derive(Clone, Debug, PartialEq)]
pub struct ModelFile {
    /// The model kind (`ModelKind::name()` in the registry, e.g. `"spatial"`).
    pub kind: String,
    /// Model-specific settings (domain, metric, m_xy, m_w, smoothing, centres, ...).
    pub meta: Value,
    /// Where the model came from.
    pub provenance: Provenance,
    /// The tensors, by name.
    pub tensors: BTreeMap<String, Tensor>,
    /// The file it was read from (for error messages); empty for a model built in memory.
    pub path: PathBuf,
}

/// The JSON document stored under [`METADATA_KEY`].
#[derive(Serialize, Deserialize)]
struct Document {
    format: String,
    version: u64,
    kind: String,
    meta: Value,
    provenance: Provenance,
    tensors: BTreeMap<String, String>,
}

/// A tensor view in the shape safetensors' serializer wants.
struct OwnedView {
    dtype: Dtype,
    shape: Vec<usize>,
    bytes: Vec<u8>,
}

impl safetensors::View for &OwnedView {
    fn dtype(&self) -> Dtype {
        self.dtype
    }
    fn shape(&self) -> &[usize] {
        &self.shape
    }
    fn data(&self) -> Cow<'_, [u8]> {
        Cow::Borrowed(&self.bytes)
    }
    fn data_len(&self) -> usize {
        self.bytes.len()
    }
}

impl ModelFile {
    /// An empty model file of the given kind.
    pub fn new(kind: impl Into<String>, meta: Value) -> ModelFile {
        ModelFile {
            kind: kind.into(),
            meta,
            provenance: Provenance::default(),
            tensors: BTreeMap::new(),
            path: PathBuf::new(),
        }
    }

    /// Add (or replace) a tensor.
    ///
    /// # Panics
    /// When the data length does not match the shape: that is a bug in the model's writer, never
    /// a property of user input.
    pub fn put(&mut self, name: &str, shape: &[usize], data: TensorData, meaning: &str) {
        let expected: usize = shape.iter().product();
        assert_eq!(data.len(), expected, "model tensor {name}: data does not fill shape {shape:?}");
        self.tensors
            .insert(name.to_string(), Tensor { shape: shape.to_vec(), data, meaning: meaning.to_string() });
    }

    /// Add an f64 tensor (see [`ModelFile::put`]).
    pub fn put_f64(&mut self, name: &str, shape: &[usize], data: Vec<f64>, meaning: &str) {
        self.put(name, shape, TensorData::F64(data), meaning)
    }
    /// Add an f32 tensor (see [`ModelFile::put`]).
    pub fn put_f32(&mut self, name: &str, shape: &[usize], data: Vec<f32>, meaning: &str) {
        self.put(name, shape, TensorData::F32(data), meaning)
    }
    /// Add a u32 tensor (see [`ModelFile::put`]).
    pub fn put_u32(&mut self, name: &str, shape: &[usize], data: Vec<u32>, meaning: &str) {
        self.put(name, shape, TensorData::U32(data), meaning)
    }
    /// Add a u8 tensor (see [`ModelFile::put`]).
    pub fn put_u8(&mut self, name: &str, shape: &[usize], data: Vec<u8>, meaning: &str) {
        self.put(name, shape, TensorData::U8(data), meaning)
    }

    /// True when a tensor of that name exists.
    pub fn has(&self, name: &str) -> bool {
        self.tensors.contains_key(name)
    }

    fn tensor(&self, name: &str) -> Result<&Tensor> {
        self.tensors.get(name).ok_or_else(|| {
            Error::format(
                self.shown_path(),
                format!("{} model file has no tensor `{name}` (it has: {})", self.kind, self.tensor_list()),
            )
        })
    }

    fn tensor_list(&self) -> String {
        self.tensors.keys().cloned().collect::<Vec<_>>().join(", ")
    }

    fn shown_path(&self) -> PathBuf {
        if self.path.as_os_str().is_empty() {
            PathBuf::from("<model in memory>")
        } else {
            self.path.clone()
        }
    }

    /// Check a tensor's shape against `expected`, where `None` is any size in that axis.
    fn check_shape(&self, name: &str, shape: &[usize], expected: &[Option<usize>]) -> Result<()> {
        let ok = shape.len() == expected.len()
            && shape.iter().zip(expected).all(|(s, e)| e.is_none_or(|e| e == *s));
        if ok {
            return Ok(());
        }
        let want: Vec<String> =
            expected.iter().map(|e| e.map_or("*".to_string(), |e| e.to_string())).collect();
        Err(Error::format(
            self.shown_path(),
            format!("tensor `{name}` has shape {shape:?}, expected [{}]", want.join(", ")),
        ))
    }

    /// A float tensor as f64 (f32 tensors are widened), with its shape checked against `expected`
    /// (`None` = any size on that axis). Errors name the file and the tensor.
    pub fn get_f64(&self, name: &str, expected: &[Option<usize>]) -> Result<(Vec<usize>, Vec<f64>)> {
        let t = self.tensor(name)?;
        self.check_shape(name, &t.shape, expected)?;
        let data = match &t.data {
            TensorData::F64(v) => v.clone(),
            TensorData::F32(v) => v.iter().map(|&x| x as f64).collect(),
            _ => {
                return Err(Error::format(
                    self.shown_path(),
                    format!("tensor `{name}` is {:?}, expected a float tensor", t.data.dtype()),
                ))
            }
        };
        Ok((t.shape.clone(), data))
    }

    /// A float tensor as f32 (f64 tensors are narrowed); shape checked as in [`ModelFile::get_f64`].
    pub fn get_f32(&self, name: &str, expected: &[Option<usize>]) -> Result<(Vec<usize>, Vec<f32>)> {
        let t = self.tensor(name)?;
        self.check_shape(name, &t.shape, expected)?;
        let data = match &t.data {
            TensorData::F32(v) => v.clone(),
            TensorData::F64(v) => v.iter().map(|&x| x as f32).collect(),
            _ => {
                return Err(Error::format(
                    self.shown_path(),
                    format!("tensor `{name}` is {:?}, expected a float tensor", t.data.dtype()),
                ))
            }
        };
        Ok((t.shape.clone(), data))
    }

    /// A u32 tensor; shape checked as in [`ModelFile::get_f64`].
    pub fn get_u32(&self, name: &str, expected: &[Option<usize>]) -> Result<(Vec<usize>, Vec<u32>)> {
        let t = self.tensor(name)?;
        self.check_shape(name, &t.shape, expected)?;
        match &t.data {
            TensorData::U32(v) => Ok((t.shape.clone(), v.clone())),
            other => Err(Error::format(
                self.shown_path(),
                format!("tensor `{name}` is {:?}, expected U32", other.dtype()),
            )),
        }
    }

    /// A u8 tensor; shape checked as in [`ModelFile::get_f64`].
    pub fn get_u8(&self, name: &str, expected: &[Option<usize>]) -> Result<(Vec<usize>, Vec<u8>)> {
        let t = self.tensor(name)?;
        self.check_shape(name, &t.shape, expected)?;
        match &t.data {
            TensorData::U8(v) => Ok((t.shape.clone(), v.clone())),
            other => Err(Error::format(
                self.shown_path(),
                format!("tensor `{name}` is {:?}, expected U8", other.dtype()),
            )),
        }
    }

    /// Store `sub`'s tensors under `prefix` (a part of a composite model: regions, hybrid); its
    /// kind and meta go wherever the composite's own meta says.
    pub fn nest(&mut self, prefix: &str, sub: ModelFile) {
        for (name, t) in sub.tensors {
            self.put(&format!("{prefix}{name}"), &t.shape, t.data, &t.meaning);
        }
    }

    /// The part stored under `prefix` by [`ModelFile::nest`], as a file of `kind` with `meta`
    /// (same path, for messages; no provenance).
    pub fn part(&self, prefix: &str, kind: &str, meta: Value) -> ModelFile {
        let mut sub = ModelFile::new(kind, meta);
        sub.path = self.path.clone();
        for (name, t) in self.tensors.iter().filter_map(|(n, t)| n.strip_prefix(prefix).map(|s| (s, t))) {
            sub.tensors.insert(name.to_string(), t.clone());
        }
        sub
    }

    /// A file of `kind` whose metadata is the serde struct `meta`.
    pub fn with_meta(kind: impl Into<String>, meta: &impl Serialize) -> ModelFile {
        ModelFile::new(kind, serde_json::to_value(meta).unwrap_or(Value::Null))
    }

    /// [`ModelFile::meta`] as the kind's typed metadata; errors name the file and the field.
    pub fn meta_as<T: serde::de::DeserializeOwned>(&self) -> Result<T> {
        T::deserialize(&self.meta).map_err(|e| {
            Error::format(self.shown_path(), format!("model metadata (`meta`) of kind `{}`: {e}", self.kind))
        })
    }

    /// Serialize to bytes (safetensors with refshare's metadata).
    pub fn to_bytes(&self) -> Result<Vec<u8>> {
        let doc = Document {
            format: FORMAT_NAME.to_string(),
            version: FORMAT_VERSION,
            kind: self.kind.clone(),
            meta: self.meta.clone(),
            provenance: self.provenance.clone(),
            tensors: self.tensors.iter().map(|(k, t)| (k.clone(), t.meaning.clone())).collect(),
        };
        let json = serde_json::to_string(&doc)
            .map_err(|e| Error::invalid("model metadata", format!("cannot encode as JSON: {e}")))?;
        let views: Vec<(String, OwnedView)> = self
            .tensors
            .iter()
            .map(|(k, t)| {
                (
                    k.clone(),
                    OwnedView { dtype: t.data.dtype(), shape: t.shape.clone(), bytes: t.data.to_le_bytes() },
                )
            })
            .collect();
        let info = HashMap::from([(METADATA_KEY.to_string(), json)]);
        safetensors::serialize(views.iter().map(|(k, v)| (k.as_str(), v)), Some(info))
            .map_err(|e| Error::invalid("model file", format!("cannot serialize: {e}")))
    }

    /// Parse bytes read from `path` (the path only names the file in errors).
    pub fn from_bytes(bytes: &[u8], path: &Path) -> Result<ModelFile> {
        let not_ours = |why: String| {
            Error::format(path, format!("not a refshare model file ({FORMAT_NAME} in safetensors): {why}"))
        };
        let (_, header) = SafeTensors::read_metadata(bytes).map_err(|e| match e {
            safetensors::SafeTensorError::MetadataIncompleteBuffer
            | safetensors::SafeTensorError::HeaderTooSmall
            | safetensors::SafeTensorError::InvalidHeaderLength => {
                Error::format(path, format!("truncated or damaged model file ({} bytes): {e}", bytes.len()))
            }
            other => not_ours(other.to_string()),
        })?;
        let json = header
            .metadata()
            .as_ref()
            .and_then(|m| m.get(METADATA_KEY))
            .ok_or_else(|| not_ours(format!("safetensors file without `{METADATA_KEY}` metadata")))?;
        let raw: Value =
            serde_json::from_str(json).map_err(|e| not_ours(format!("metadata is not JSON: {e}")))?;
        if raw.get("format").and_then(Value::as_str) != Some(FORMAT_NAME) {
            return Err(not_ours(format!(
                "metadata `format` is {}",
                raw.get("format").unwrap_or(&Value::Null)
            )));
        }
        match raw.get("version").and_then(Value::as_u64) {
            Some(v) if v <= FORMAT_VERSION && v >= 1 => {}
            Some(v) => {
                return Err(Error::format(
                    path,
                    format!(
                        "model file format version {v} is newer than this refshare ({}) reads \
                         (version {FORMAT_VERSION}): upgrade refshare",
                        env!("CARGO_PKG_VERSION")
                    ),
                ))
            }
            None => return Err(not_ours("metadata has no numeric `version`".to_string())),
        }
        let doc: Document = serde_json::from_value(raw)
            .map_err(|e| Error::format(path, format!("model metadata is malformed: {e}")))?;
        let st = SafeTensors::deserialize(bytes)
            .map_err(|e| Error::format(path, format!("truncated or damaged model file: {e}")))?;
        let mut tensors = BTreeMap::new();
        for (name, view) in st.tensors() {
            let raw = view.data();
            let data = match view.dtype() {
                Dtype::F64 => TensorData::F64(
                    raw.chunks_exact(8).map(|c| f64::from_le_bytes(c.try_into().expect("8 bytes"))).collect(),
                ),
                Dtype::F32 => TensorData::F32(
                    raw.chunks_exact(4).map(|c| f32::from_le_bytes(c.try_into().expect("4 bytes"))).collect(),
                ),
                Dtype::U32 => TensorData::U32(
                    raw.chunks_exact(4).map(|c| u32::from_le_bytes(c.try_into().expect("4 bytes"))).collect(),
                ),
                Dtype::U8 => TensorData::U8(raw.to_vec()),
                other => {
                    return Err(Error::format(
                        path,
                        format!("tensor `{name}` has unsupported dtype {other:?}"),
                    ))
                }
            };
            let meaning = doc.tensors.get(&name).cloned().unwrap_or_default();
            tensors.insert(name, Tensor { shape: view.shape().to_vec(), data, meaning });
        }
        Ok(ModelFile {
            kind: doc.kind,
            meta: doc.meta,
            provenance: doc.provenance,
            tensors,
            path: path.to_path_buf(),
        })
    }

    /// Read a model file.
    pub fn load(path: &Path) -> Result<ModelFile> {
        let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
        ModelFile::from_bytes(&bytes, path)
    }

    /// Write atomically: a temporary file in the same folder, flushed, then renamed over `path`.
    pub fn save(&self, path: &Path) -> Result<()> {
        let bytes = self.to_bytes()?;
        atomic_write_bytes(path, &bytes)
    }
}

/// Write `bytes` to `path` atomically (the one writer of every refshare file).
pub(crate) fn atomic_write_bytes(path: &Path, bytes: &[u8]) -> Result<()> {
    crate::fsutil::atomic_write(path, |out| out.write_all(bytes))
}

/// The current UTC time as `YYYY-MM-DDTHH:MM:SSZ` (civil-from-days, no time-zone crate needed).
fn utc_now() -> String {
    let secs =
        std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map(|d| d.as_secs()).unwrap_or(0);
    let (days, rem) = ((secs / 86_400) as i64, secs % 86_400);
    // Howard Hinnant's days-to-civil algorithm.
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + i64::from(month <= 2);
    format!("{year:04}-{month:02}-{day:02}T{:02}:{:02}:{:02}Z", rem / 3600, rem % 3600 / 60, rem % 60)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn example() -> ModelFile {
        let mut f = ModelFile::new("homogeneous", serde_json::json!({"m_w": 0.5}));
        f.put_f64("rbf.centres", &[2, 3], vec![0.1, 0.2, 0.3, 1.0, -2.0, 1e-300], "centres");
        f.put_f32("albedo", &[1, 2, 3], vec![0.5; 6], "albedo");
        f.put_u8("labels", &[3], vec![0, 1, 2], "labels");
        f.put_u32("offsets", &[2], vec![0, 7], "offsets");
        f.provenance = Provenance::now("/tmp/cap", vec!["a.exr".into()], serde_json::json!({"k": 1}), 9);
        f
    }

    #[test]
    fn bytes_round_trip_exactly() {
        let f = example();
        let bytes = f.to_bytes().unwrap();
        let mut g = ModelFile::from_bytes(&bytes, Path::new("x.rsm")).unwrap();
        assert_eq!(g.path, PathBuf::from("x.rsm"));
        g.path = PathBuf::new();
        assert_eq!(f, g);
    }

    #[test]
    fn shape_and_missing_tensor_errors_name_the_tensor() {
        let f = example();
        let e = f.get_f64("rbf.centres", &[None, Some(5)]).unwrap_err().to_string();
        assert!(e.contains("rbf.centres") && e.contains("[2, 3]"), "{e}");
        let e = f.get_f64("rbf.lambda", &[None]).unwrap_err().to_string();
        assert!(e.contains("rbf.lambda") && e.contains("albedo"), "{e}");
        let e = f.get_u8("albedo", &[None, None, None]).unwrap_err().to_string();
        assert!(e.contains("expected U8"), "{e}");
        let (shape, v) = f.get_f64("albedo", &[Some(1), Some(2), Some(3)]).unwrap();
        assert_eq!((shape, v), (vec![1, 2, 3], vec![0.5; 6]));
    }

    #[test]
    fn utc_date_has_the_right_shape() {
        let d = utc_now();
        assert_eq!(d.len(), 20, "{d}");
        assert!(d.starts_with("20") && d.ends_with('Z'));
    }
}
