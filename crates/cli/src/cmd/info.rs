//! `refshare info`: describe a model file: kind, settings, centres, tensors, provenance, size.

use crate::util;
use anyhow::{Context, Result};
use refshare::model_file::ModelFile;
use std::path::PathBuf;

/// Arguments of `refshare info`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Model file.
    pub model: PathBuf,
    /// Print the description as JSON.
    #[arg(long)]
    pub json: bool,
}

/// Run `refshare info`.
pub fn run(args: Args) -> Result<()> {
    let file = ModelFile::load(&args.model)?;
    // Loading the model too proves the file is complete enough to render with.
    let model = refshare::registry::model_from_file(&file)?;
    let size = std::fs::metadata(&args.model).with_context(|| format!("{}", args.model.display()))?.len();
    let tensors: Vec<serde_json::Value> = file
        .tensors
        .iter()
        .map(|(name, t)| serde_json::json!({ "name": name, "shape": t.shape, "meaning": t.meaning }))
        .collect();
    if args.json {
        let doc = serde_json::json!({
            "file": args.model.display().to_string(),
            "bytes": size,
            "kind": file.kind,
            "model": model.name(),
            "meta": file.meta,
            "provenance": file.provenance,
            "tensors": tensors,
        });
        println!("{}", serde_json::to_string_pretty(&doc)?);
        return Ok(());
    }
    let p = &file.provenance;
    println!("file:      {} ({})", args.model.display(), util::human_bytes(size));
    println!("kind:      {}", file.kind);
    println!("model:     {}", model.name());
    println!("settings:  {}", serde_json::to_string(&file.meta)?);
    if let Some(c) = file.meta.get("centres") {
        println!("centres:   {c}");
    }
    println!("capture:   {}", p.capture);
    println!("inputs:    {} image(s): {}", p.inputs.len(), p.inputs.join(", "));
    println!("seed:      {}", p.seed);
    println!("version:   refshare {}", p.refshare_version);
    if !p.date.is_empty() {
        println!("date:      {}", p.date);
    }
    if !p.command.is_empty() {
        println!("command:   {}", p.command);
    }
    println!("fit settings: {}", serde_json::to_string(&p.settings)?);
    if let Some(lines) = p.auto.as_ref().and_then(|a| a["lines"].as_array()) {
        for line in lines.iter().filter_map(|l| l.as_str()) {
            println!("{line}");
        }
    }
    println!("tensors:");
    for (name, t) in &file.tensors {
        println!("  {name:<24} {:<14} {}", format!("{:?}", t.shape), t.meaning);
    }
    Ok(())
}
