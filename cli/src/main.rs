//! The `mlmap` command.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{anyhow, bail, Context, Result};
use clap::{Args, Parser, Subcommand};
use mlmap::core::atomic;
use mlmap::core::output_dir::StagedDir;
use mlmap::{config, dataset, setup};
use mlmap_cli::{bench, eval, progress, summary};
use serde_json::json;

#[derive(Parser)]
#[command(name = "mlmap", version, about = "Multilayer Bayesian kernel inference mapping")]
struct Cli {
    /// Worker threads (default: all cores). Results do not depend on it.
    #[arg(long, global = true)]
    threads: Option<usize>,
    /// Print a machine-readable JSON summary on stdout.
    #[arg(long, global = true)]
    json: bool,
    #[command(subcommand)]
    command: Command,
}

#[derive(Args, Clone)]
struct ConfigArgs {
    /// Method YAML (config/methods/*.yaml).
    #[arg(long)]
    method: Option<PathBuf>,
    /// Dataset YAML (config/datasets/*.yaml); its values override the method's.
    #[arg(long)]
    dataset: Option<PathBuf>,
    /// Override any parameter: --set key=value (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    sets: Vec<String>,
    /// Build what this original executable builds where the configuration is
    /// silent (its layer set, its defaults), as the ROS node of that name does:
    /// bgkoctomap_semantics_node, kitti_node, tartanair_node, cassie_node,
    /// bgkoctomap_static_node, la3dm_server.
    #[arg(long, value_name = "EXECUTABLE")]
    original: Option<mlmap::original::Executable>,
}

#[derive(Subcommand)]
enum Command {
    /// The whole pipeline on the built-in synthetic world: map, evaluate, write
    /// DIR/map.mlmap, DIR/metrics.json and PNG images; print the table.
    Demo {
        #[arg(long, default_value = "demo_out")]
        out: PathBuf,
        /// Override a built-in parameter: --set key=value (repeatable; `synthetic.seed=11`).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        sets: Vec<String>,
        /// Map the camera frames labelled by this ONNX network instead of the simulated
        /// network's LiDAR labels (same as --set model=FILE).
        #[arg(long)]
        model: Option<PathBuf>,
    },
    /// Segment every PNG/JPG of a folder with the ONNX network: writes OUT/<stem>_semantic.png
    /// (class ids), OUT/<stem>_traversability.png (round(255·P(traversable))) and
    /// OUT/<stem>_overlay.png (image blended with the label set's colours).
    Segment {
        /// ONNX model (input `image`, outputs `semantic_logits`, `traversability_logits`).
        #[arg(long)]
        model: PathBuf,
        /// Folder of images (sorted by name).
        #[arg(long)]
        images: PathBuf,
        #[arg(long)]
        out: PathBuf,
        /// Label set for the overlay colours (built-in name or file; default: synthetic).
        #[arg(long)]
        label_set: Option<String>,
        /// Images per network run (consecutive images of the same size are batched).
        #[arg(long, default_value_t = 1)]
        batch: usize,
    },
    /// Map a dataset and write DIR/map.mlmap and DIR/summary.json.
    Run {
        #[command(flatten)]
        cfg: ConfigArgs,
        #[arg(long)]
        out: PathBuf,
        /// Continue this saved map instead of starting an empty one (its parameters
        /// and layers must be the configuration's).
        #[arg(long, value_name = "MAP")]
        resume: Option<PathBuf>,
        /// First scan to map (default: 0; with --resume, the number of scans the map
        /// holds, which continues an interrupted run of the same dataset).
        #[arg(long, conflicts_with = "scans")]
        start: Option<usize>,
        /// Map only scans A to B−1 (`A..B`; `A..` to the end): one shard of a
        /// dataset, for `mlmap merge`.
        #[arg(long, value_name = "A..B", value_parser = parse_scan_range)]
        scans: Option<(usize, Option<usize>)>,
    },
    /// Add maps of the same parameters and layers (shards of one dataset) into one.
    Merge {
        /// The merged map file.
        #[arg(long)]
        out: PathBuf,
        /// The maps to add, at least two.
        #[arg(required = true, num_args = 2..)]
        maps: Vec<PathBuf>,
    },
    /// Every layer's value at a point.
    Query {
        #[arg(long)]
        map: PathBuf,
        /// x,y,z in the map frame.
        #[arg(long, allow_hyphen_values = true)]
        point: String,
    },
    /// Evaluate a map.
    Eval {
        #[command(subcommand)]
        what: EvalCommand,
    },
    /// Time the mapping of a dataset: per-scan median/min/max and peak memory.
    Bench {
        #[command(flatten)]
        cfg: ConfigArgs,
    },
    /// Parameters, layers, cell counts and memory of a map file.
    Info { map: PathBuf },
    /// Export a map: OctoMap .bt / .ot, PLY of cell centres, top-down PNG (see src/export/mod.rs).
    Export {
        map: PathBuf,
        /// bt | ot | ply | png.
        #[arg(long)]
        format: String,
        /// Layer to export (default: by format; PLY: all layers).
        #[arg(long)]
        layer: Option<String>,
        /// occupancy | class | mean | variance (default: by the layer's kind).
        #[arg(long)]
        field: Option<String>,
        /// Label set for class colours (built-in name, file, or config/labels/NAME.yaml).
        #[arg(long)]
        labels: Option<String>,
        #[arg(long)]
        out: PathBuf,
    },
    /// OctoMap baseline: map the scans with liboctomap's insertPointCloud (same
    /// resolution and max_range), write FILE (.bt, or .ot by its name), report ms per scan.
    Octomap {
        #[command(flatten)]
        cfg: ConfigArgs,
        #[arg(long)]
        out: PathBuf,
        #[command(flatten)]
        model: mlmap_cli::octomap_baseline::SensorModelArgs,
    },
    /// Self-supervised traversability labels: elevation map from the scans, slope/step/roughness
    /// filters, projection into the camera frames (synthetic world), IoU against the ground truth;
    /// writes label PNGs, grid PNGs and DIR/summary.json. `--set label.window=N|all`,
    /// `label.semantic=none|pixel|cells`, `label.drift_seed=N`, ... (see src/label.rs).
    Label {
        /// Dataset YAML (synthetic, semantickitti or `format: tartanair` with `dir`).
        #[arg(long)]
        dataset: PathBuf,
        /// Labelling config YAML (config/labeling/*.yaml); default by dataset.
        #[arg(long)]
        method: Option<PathBuf>,
        /// Override a dataset parameter or a `label.*` option: --set key=value (repeatable).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        sets: Vec<String>,
        #[arg(long)]
        out: PathBuf,
    },
    /// Publish a dataset as PointCloud2 + TF to a ROS master (runs `mlmap-play`, built with
    /// the ROS nodes; `mlmap play --help` lists its options).
    #[command(disable_help_flag = true)]
    Play {
        #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
        args: Vec<String>,
    },
}

#[derive(Subcommand)]
enum EvalCommand {
    /// Occupancy precision/recall/F1/IoU and unknown share against an OctoMap truth (.bt/.ot)
    /// or a synthetic world's exact truth (its dataset .yaml); with moving objects, also the
    /// ghost cells: OCCUPIED where an object has left.
    Occupancy {
        /// An OctoMap .bt / .ot file, or a synthetic dataset file (`format: synthetic`).
        #[arg(long)]
        truth: PathBuf,
        /// An mlmap map (its occupancy layer, else its semantic layer).
        #[arg(long, required_unless_present = "octomap", conflicts_with = "octomap")]
        map: Option<PathBuf>,
        /// An OctoMap .bt / .ot file.
        #[arg(long)]
        octomap: Option<PathBuf>,
        /// Layer of --map to score.
        #[arg(long)]
        layer: Option<String>,
    },
    /// Point-query mIoU (S-BKI protocol) against the dataset's ground truth.
    Points {
        /// A saved map to score by the final protocol; without it the command maps the dataset itself.
        #[arg(long)]
        map: Option<PathBuf>,
        #[command(flatten)]
        cfg: ConfigArgs,
        /// Semantic layer to score.
        #[arg(long, default_value = "semantic")]
        layer: String,
        /// final: every point in the map of all scans; online: scan i's points
        /// right after scan i is inserted; both: one mapping pass gives both.
        #[arg(long, value_enum, default_value = "final")]
        protocol: eval::Protocol,
        /// Score only points within this distance (m) of their own scan's origin.
        #[arg(long, value_name = "METRES")]
        max_range: Option<f64>,
        /// Also report the mean IoU over the classes with at least N ground-truth points.
        #[arg(long, value_name = "N")]
        min_points: Option<u64>,
        /// Read the ground truth by this evaluation map of the label set
        /// (`default`: its learning map; `original`: the original evaluation's, lane-marking unlabelled).
        #[arg(long, value_name = "NAME")]
        label_set: Option<String>,
    },
    /// Traversability IoU of single-frame segmentation vs map layers: image
    /// reprojection on the synthetic world, point queries on LiDAR datasets.
    Traversability {
        #[arg(long)]
        map: PathBuf,
        #[command(flatten)]
        cfg: ConfigArgs,
        /// Traversability layers to score (repeatable).
        #[arg(long = "layer", default_values = ["traversability", "semantic_traversability"])]
        layers: Vec<String>,
    },
}

fn load_config(a: &ConfigArgs) -> Result<config::RawConfig> {
    let mut c = config::load(a.method.as_deref(), a.dataset.as_deref(), &a.sets)?;
    if let Some(exe) = a.original {
        mlmap::original::apply(&mut c, exe)?;
    }
    for w in mlmap::setup::warnings(&c) {
        eprintln!("warning: {w}");
    }
    for o in &c.overrides {
        eprintln!("note: {o}");
    }
    Ok(c)
}

/// What a mapping command runs with: each parameter, its value and its source.
fn print_parameters(c: &config::RawConfig) {
    eprintln!("parameters (unset ones take the original's code defaults):");
    for line in c.describe() {
        eprintln!("  {line}");
    }
}

/// `A..B` (half-open, as a Rust range) or `A..` (to the end).
fn parse_scan_range(s: &str) -> Result<(usize, Option<usize>), String> {
    let (a, b) = s.split_once("..").ok_or_else(|| format!("`{s}` is not A..B"))?;
    let number = |t: &str| t.trim().parse::<usize>().map_err(|_| format!("`{t}` in `{s}` is not a scan number"));
    let first = number(a)?;
    let end = if b.trim().is_empty() { None } else { Some(number(b)?) };
    match end {
        Some(e) if e < first => Err(format!("`{s}` ends before it starts")),
        _ => Ok((first, end)),
    }
}

fn parse_point(s: &str) -> Result<[f64; 3]> {
    let v: Vec<f64> = s
        .split(',')
        .map(|t| t.trim().parse::<f64>().map_err(|_| anyhow!("--point {s}: `{t}` is not a number")))
        .collect::<Result<_>>()?;
    if v.len() != 3 {
        bail!("--point {s}: expected x,y,z");
    }
    Ok([v[0], v[1], v[2]])
}

fn print(json_mode: bool, value: &serde_json::Value, human: impl FnOnce() -> String) {
    if json_mode {
        println!("{}", serde_json::to_string_pretty(value).expect("json"));
    } else {
        print!("{}", human());
    }
}

fn run(cli: &Cli) -> Result<()> {
    match &cli.command {
        Command::Demo { out, sets, model } => {
            let mut sets = sets.clone();
            if let Some(m) = model {
                // A JSON string is a YAML scalar that survives any path.
                sets.push(format!("model={}", serde_json::to_string(&m.display().to_string())?));
            }
            let outcome = mlmap_cli::demo::run(out, &sets)?;
            print(cli.json, &outcome.metrics, || {
                format!(
                    "{}written to {}: map.mlmap, metrics.json, {} images ({:.1} s)\n",
                    mlmap_cli::demo::table(&outcome.metrics),
                    out.display(),
                    outcome.metrics["images"].as_array().map_or(0, |a| a.len()),
                    outcome.metrics["seconds"].as_f64().unwrap_or(0.0)
                )
            });
        }
        Command::Segment { model, images, out, label_set, batch } => {
            let threads = cli.threads.unwrap_or(0);
            let (v, human) = mlmap_cli::segment::run_cli(model, images, out, threads, *batch, label_set.as_deref())?;
            print(cli.json, &v, || human);
        }
        Command::Run { cfg, out, resume, start, scans } => {
            let c = load_config(cfg)?;
            print_parameters(&c);
            let source = dataset::open(&c)?;
            let mut map = match resume {
                Some(saved) => setup::resume_map(&c, saved)?,
                None => setup::new_map(&c)?,
            };
            let (first, end) = match scans {
                Some((a, b)) => (*a, b.unwrap_or(source.len())),
                None => (start.unwrap_or(if resume.is_some() { map.scans() as usize } else { 0 }), source.len()),
            };
            if first > source.len() {
                bail!("first scan {first}: {} has {} scans", source.describe(), source.len());
            }
            if end > source.len() {
                bail!("--scans {first}..{end}: {} has {} scans", source.describe(), source.len());
            }
            // Found now, not after every scan is mapped.
            if out.is_dir() {
                tempfile::tempfile_in(out).with_context(|| format!("cannot write into {}", out.display()))?;
            }
            // The map and its summary replace the previous run's together.
            let staged = StagedDir::new(out, &["map.mlmap", "summary.json"])?;
            if !staged.is_whole() {
                eprintln!("warning: {} is replaced file by file (it holds the working folder)", out.display());
            }
            // Bounded memory: the spill file lives beside the map (anonymous: gone with the process).
            setup::bound_memory(&c, &mut map, staged.path())?;
            let t = Instant::now();
            let bar = progress::bar((end - first) as u64, "mapping");
            for i in first..end {
                let scan = source.scan(i)?;
                map.insert(&scan).with_context(|| format!("scan {i} of {}", source.describe()))?;
                bar.inc(1);
            }
            bar.finish_and_clear();
            let seconds = t.elapsed().as_secs_f64();
            setup::save_map(&map, &staged.path().join("map.mlmap"))?;
            let path = out.join("map.mlmap");
            let s = summary::summarize(&map, Some(&path));
            let mut v = serde_json::to_value(&s)?;
            v["seconds"] = json!(seconds);
            v["dataset"] = json!(source.describe());
            v["config"] = c.to_json();
            v["parameters"] = c.provenance();
            if let Some(m) = mlmap_cli::bench::MemoryReport::of(&map) {
                v["memory"] = serde_json::to_value(m)?;
            }
            atomic::write_bytes_atomic(
                &staged.path().join("summary.json"),
                serde_json::to_string_pretty(&v)?.as_bytes(),
            )?;
            staged.commit()?;
            print(cli.json, &v, || format!("{}map written to {} ({seconds:.2} s)\n", s.table(), path.display()));
        }
        Command::Merge { out, maps } => {
            let t = Instant::now();
            let inputs: Vec<&std::path::Path> = maps.iter().map(PathBuf::as_path).collect();
            let merged = setup::merge_maps(&inputs)?;
            setup::save_map(&merged, out)?;
            let s = summary::summarize(&merged, Some(out));
            let mut v = serde_json::to_value(&s)?;
            v["inputs"] = json!(maps.iter().map(|p| p.display().to_string()).collect::<Vec<_>>());
            v["seconds"] = json!(t.elapsed().as_secs_f64());
            print(cli.json, &v, || format!("{}{} maps merged into {}\n", s.table(), maps.len(), out.display()));
        }
        Command::Query { map, point } => {
            let p = parse_point(point)?;
            let m = setup::load_map(map)?;
            let values = m.value_at(p)?;
            let obj: serde_json::Map<String, serde_json::Value> =
                values.iter().map(|(n, v)| (n.clone(), serde_json::to_value(v).expect("json"))).collect();
            let v = json!({ "point": p, "layers": obj });
            print(cli.json, &v, || {
                values.iter().map(|(n, v)| format!("{n}: {}\n", serde_json::to_string(v).expect("json"))).collect()
            });
        }
        Command::Eval { what: EvalCommand::Points { map, cfg, layer, protocol, max_range, min_points, label_set } } => {
            let mut c = load_config(cfg)?;
            if let Some(name) = label_set {
                c.set(&format!("evaluation_map={name}"))?;
            }
            if let Some(r) = max_range {
                if !(r.is_finite() && *r > 0.0) {
                    bail!("--max-range {r}: give a positive distance in metres");
                }
            }
            let opts = eval::PointOptions { max_range: *max_range, min_points: *min_points };
            let source = dataset::open(&c)?;
            let e = match (map, protocol) {
                (Some(path), eval::Protocol::Final) => {
                    eval::eval_points(&setup::load_map(path)?, layer, source.as_ref(), &opts)?
                }
                (Some(_), _) => {
                    bail!("the online protocol maps the dataset itself, scan by scan: drop --map")
                }
                (None, _) => {
                    let mut m = setup::new_map(&c)?;
                    let bar = progress::bar(source.len() as u64 * protocol.passes(), "mapping and scoring");
                    let e = eval::map_and_eval_source(&mut m, layer, source.as_ref(), &opts, *protocol, || bar.inc(1))?;
                    bar.finish_and_clear();
                    e
                }
            };
            let v = serde_json::to_value(&e)?;
            print(cli.json, &v, || e.table());
        }
        Command::Eval { what: EvalCommand::Traversability { map, cfg, layers } } => {
            let c = load_config(cfg)?;
            let m = setup::load_map(map)?;
            let names: Vec<&str> = layers.iter().map(String::as_str).collect();
            let (protocol, t) = eval::traversability_table(&m, &c, &names)?;
            let row = |r: &eval::IouRow| json!({"untraversable_iou": r.untraversable_iou, "traversable_iou": r.traversable_iou, "mean_iou": r.mean_iou});
            let mut v = json!({ "protocol": protocol, "samples": t.samples, "segmentation": row(&t.segmentation) });
            for (n, r) in &t.layers {
                v[n.as_str()] = row(r);
            }
            let voxel = eval::voxel_table(&m, &c, &names)?;
            if let Some(vx) = &voxel {
                let mut vj = json!({ "cells": vx.cells, "segmentation": row(&vx.segmentation) });
                for (n, r) in &vx.layers {
                    vj[n.as_str()] = row(r);
                }
                v["voxel"] = vj;
            }
            print(cli.json, &v, || {
                let mut s = format!("{protocol}, {} samples          untrav.   trav.    mean\n", t.samples);
                let line = |n: &str, r: &eval::IouRow| {
                    format!("{n:<28} {:>7.2} {:>7.2} {:>7.2}\n", r.untraversable_iou, r.traversable_iou, r.mean_iou)
                };
                s.push_str(&line("segmentation", &t.segmentation));
                for (n, r) in &t.layers {
                    s.push_str(&line(n, r));
                }
                if let Some(vx) = &voxel {
                    s.push_str(&format!("voxels, {} cells\n", vx.cells));
                    s.push_str(&line("last network call per cell", &vx.segmentation));
                    for (n, r) in &vx.layers {
                        s.push_str(&line(n, r));
                    }
                }
                s
            });
        }
        Command::Bench { cfg } => {
            let c = load_config(cfg)?;
            print_parameters(&c);
            let source = dataset::open(&c)?;
            let mut map = setup::new_map(&c)?;
            setup::bound_memory(&c, &mut map, &std::env::temp_dir())?;
            let bar = progress::bar(source.len() as u64, "bench");
            let r = bench::bench(&mut map, source.as_ref(), |_| bar.inc(1))?;
            bar.finish_and_clear();
            let file = bench::time_map_file(&map, &std::env::temp_dir())?;
            let mut v = serde_json::to_value(&r)?;
            v["map_file"] = serde_json::to_value(&file)?;
            v["parameters"] = c.provenance();
            print(cli.json, &v, || {
                let stages: Vec<String> =
                    r.stages_ms.iter().map(|s| format!("{} {:.2}", s.name, s.ms.median)).collect();
                format!(
                    "{} scans, {} threads, layers {:?}\nper scan: median {:.2} ms  min {:.2}  max {:.2}\nmedian by tenth of the run (ms): {}\nblocks by tenth: {:?}\nstage medians (ms): {}\npeak RSS {:.1} MB, {} blocks, {} cells, {:.1} bytes/cell\nmap file {:.1} MB: save {:.0} ms ({:.2} s/GB), load {:.0} ms ({:.2} s/GB); peak RSS after save {:.1} MB\n",
                    r.scans, r.threads, r.layers, r.per_scan_ms.median, r.per_scan_ms.min, r.per_scan_ms.max, r.per_scan_ms.deciles.iter().map(|d| format!("{d:.2}")).collect::<Vec<_>>().join(" "), r.blocks_by_decile, stages.join(", "), r.peak_rss_mb, r.blocks, r.cells, r.bytes_per_cell,
                    file.bytes as f64 / 1e6, file.save_ms, file.save_s_per_gb, file.load_ms, file.load_s_per_gb, file.peak_rss_mb_saved
                )
            });
        }
        Command::Play { args } => play(args)?,
        Command::Label { dataset, method, sets, out } => {
            let v = mlmap_cli::label::run(dataset, method.as_deref(), sets, out)?;
            print(cli.json, &v, || format!("{}{}", mlmap_cli::label::table(&v), mlmap_cli::label::written_to(out, &v)));
        }
        Command::Export { map, format, layer, field, labels, out } => {
            let (v, human) = mlmap_cli::export::run_cli(map, format, layer, field, labels, out)?;
            print(cli.json, &v, || human);
        }
        Command::Octomap { cfg, out, model } => {
            let c = load_config(cfg)?;
            let (v, human) = mlmap_cli::octomap_baseline::run_cli(&c, model, out)?;
            print(cli.json, &v, || human);
        }
        Command::Eval { what: EvalCommand::Occupancy { truth, map, octomap, layer } } => {
            let (v, human) = eval::run_occupancy_cli(truth, map.as_deref(), octomap.as_deref(), layer.as_deref())?;
            print(cli.json, &v, || human);
        }
        Command::Info { map } => {
            let m = setup::load_map(map)?;
            let s = summary::summarize(&m, Some(map));
            let mut v = serde_json::to_value(&s)?;
            v["params"] = serde_json::to_value(m.params())?;
            v["file_bytes"] = json!(std::fs::metadata(map).map(|x| x.len()).unwrap_or(0));
            let stats = summary::layer_statistics(&m);
            v["statistics"] = serde_json::to_value(&stats)?;
            print(cli.json, &v, || {
                let p = m.params();
                let mut t = format!(
                    "{}resolution {} m, block_depth {}, sf2 {}, ell {}, compat {:?}\n",
                    s.table(),
                    p.geometry.resolution(),
                    p.geometry.block_depth(),
                    p.kernel.sf2,
                    p.kernel.ell,
                    p.compat(),
                );
                t.push_str("layer                    kind             blocks      MB  states\n");
                for l in &s.layers {
                    let states: Vec<String> = l.states.iter().map(|(k, n)| format!("{k} {n}")).collect();
                    t.push_str(&format!(
                        "{:<24} {:<14} {:>8} {:>7.1}  {}\n",
                        l.name,
                        l.kind,
                        l.blocks,
                        l.memory_bytes as f64 / 1e6,
                        states.join(", ")
                    ));
                }
                t.push_str(&summary::statistics_table(&stats));
                t
            });
        }
    }
    Ok(())
}

/// Runs `mlmap-play` from beside this executable (it needs rosrust, so it is
/// built in the `nodes/` crate, not in this one).
fn play(args: &[String]) -> Result<()> {
    let exe = std::env::current_exe()?;
    let player = exe.with_file_name("mlmap-play");
    if !player.exists() {
        anyhow::bail!(
            "mlmap play needs {}: build the ROS nodes with `cargo build --release -p mlmap-nodes` \
             (scripts/setup.sh installs Debian's ROS)",
            player.display()
        );
    }
    let status = std::process::Command::new(&player).args(args).status()?;
    if !status.success() {
        anyhow::bail!("{} exited with {status}", player.display());
    }
    Ok(())
}

/// The most worker threads `--threads` may ask for.
const MAX_THREADS: usize = 1024;

fn main() {
    let cli = Cli::parse();
    mlmap::allocator::keep_freed_buffers();
    if let Some(n) = cli.threads {
        // Far more threads than cores only costs memory, and thread start-up fails long before 2^16.
        if n > MAX_THREADS {
            eprintln!("error: --threads {n}: at most {MAX_THREADS} (results do not depend on the number)");
            std::process::exit(1);
        }
        if let Err(e) = rayon::ThreadPoolBuilder::new().num_threads(n.max(1)).build_global() {
            eprintln!("error: cannot start {n} threads: {e}");
            std::process::exit(1);
        }
    }
    if let Err(e) = run(&cli) {
        let chain: Vec<String> = e.chain().map(|c| c.to_string()).collect();
        eprintln!("error: {}", chain.join(": "));
        std::process::exit(1);
    }
}
