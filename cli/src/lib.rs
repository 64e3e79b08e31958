//! mlmap-cli: the `mlmap` command and the work behind its subcommands.
//!
//! The binary (`src/main.rs`) parses arguments; this library holds what the
//! subcommands do, so the end-to-end tests can call it too: the demo
//! ([`demo`]), the evaluation protocols ([`eval`]), `mlmap bench` ([`bench`]),
//! self-supervised labelling runs ([`label`]), `mlmap segment` ([`segment`]),
//! the OctoMap baseline ([`octomap_baseline`]) and a run's `summary.json`
//! ([`summary`]). Maps, configuration and datasets come from the `mlmap`
//! library; exports and pictures from `mlmap-io`.
//!
//! ```no_run
//! let outcome = mlmap_cli::demo::run(std::path::Path::new("demo_out"), &[]).unwrap();
//! println!("{}", mlmap_cli::demo::table(&outcome.metrics));
//! ```
pub mod bench;
pub mod demo;
pub mod eval;
pub mod export;
pub mod label;
pub mod octomap_baseline;
pub mod progress;
pub mod segment;
pub mod summary;
