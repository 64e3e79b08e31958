//! `mlmap export`: a saved map to an OctoMap, PLY or PNG file.

use std::path::Path;
use std::str::FromStr;

use anyhow::Result;
use mlmap_io::export::{export, ExportOptions, Field, Format};

/// `mlmap export`: runs the export and returns the JSON summary and a line for people.
pub fn run_cli(
    map_path: &Path,
    format: &str,
    layer: &Option<String>,
    field: &Option<String>,
    labels: &Option<String>,
    out: &Path,
) -> Result<(serde_json::Value, String)> {
    let format: Format = format.parse()?;
    let field = field.as_deref().map(Field::from_str).transpose()?;
    let map = mlmap::setup::load_map(map_path)?;
    let options = ExportOptions { layer: layer.clone(), field, labels: labels.clone() };
    let report = export(&map, format, &options, out)?;
    let v = serde_json::to_value(&report)?;
    let human = format!(
        "{} of layer {} written to {} ({} {})\n",
        serde_json::to_string(&report.format)?.trim_matches('"'),
        report.layer.as_deref().unwrap_or("(all)"),
        report.path,
        report.items,
        match format {
            Format::Bt | Format::Ot => "leaves",
            Format::Ply => "points",
            Format::Png => "cells drawn",
        }
    );
    Ok((v, human))
}
