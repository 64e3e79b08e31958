//! Seeded mutation tests ("fuzzing") of readers and decoders, run as ordinary tests.
//!
//! A [`Target`] takes a reader's name, a few valid inputs (seeds) and a check
//! that reads one input: `Ok` if it was read, `Err` with a message if it was
//! refused. [`Target::run`] feeds the check every kept regression case
//! (`<repo>/tests/fuzz-cases/<reader>/*`), the seeds unchanged, then
//! `MLMAP_FUZZ_CASES` (default 300) mutants drawn from `MLMAP_FUZZ_SEED`, so
//! the default run is the same every time. Each case runs on its own thread:
//! a panic or a case still running after 10 s (a hang detector, not a speed
//! limit) fails the test once every case has run, and the input is saved
//! under `<tmp>/fuzz-found/<reader>/`. An abort (an allocation failure, a C++
//! `abort()`) kills the process instead; the case it was running is then
//! left in `<tmp>/fuzz-found/<reader>/in-flight.bin`.
//!
//! Only `std` is used (here and in `fuzz/mutator.rs`, the mutations):
//! octomap-bridge, which may not depend on mlmap, includes this file in its
//! tests by `#[path]`.
//!
//! ```no_run
//! use mlmap_core::testing::fuzz::Target;
//!
//! Target::new("digits")
//!     .seed(b"12 34".to_vec())
//!     .text()
//!     .run(|bytes| {
//!         let text = std::str::from_utf8(bytes).map_err(|e| e.to_string())?;
//!         text.split_whitespace().map(|t| t.parse::<u32>().map(drop).map_err(|e| format!("`{t}`: {e}"))).collect()
//!     });
//! ```

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::{Cell, RefCell};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};
use std::sync::{mpsc, Arc, Once};
use std::time::Duration;

// A path relative to this file, so that the `#[path]` include of octomap-bridge finds it too.
#[path = "fuzz/mutator.rs"]
mod mutator;
pub use mutator::{Mutator, Rng};

/// Mutants per reader when `MLMAP_FUZZ_CASES` is not set.
pub const DEFAULT_CASES: usize = 300;
/// The mutants' seed when `MLMAP_FUZZ_SEED` is not set.
pub const DEFAULT_SEED: u64 = 0x6d6c_6d61_7066_757a;
/// A case still running after this long is a hang.
pub const HANG_AFTER: Duration = Duration::from_secs(10);
/// Worker threads get the main thread's stack, so recursion limits are the ones readers meet.
const WORKER_STACK: usize = 8 << 20;
const WORKER_PREFIX: &str = "fuzz:";

/// How one case ended.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Outcome {
    Read,
    Refused,
    /// The message and where it was raised.
    Panic(String),
    Hang,
    /// Refused with an empty message, which tells a user nothing.
    EmptyError,
}

/// An input that made the reader fail, as saved.
#[derive(Clone, Debug)]
pub struct Found {
    pub case: String,
    pub outcome: Outcome,
    pub saved: Option<PathBuf>,
}

/// What a run did.
#[derive(Clone, Debug, Default)]
pub struct Report {
    pub reader: String,
    pub seed: u64,
    pub kept: usize,
    pub seeds: usize,
    pub mutants: usize,
    pub read: usize,
    pub refused: usize,
    pub panics: usize,
    pub hangs: usize,
    pub empty_errors: usize,
    /// Panics the reader caught itself (the rosbag crate's, which `RosBagSource::open` turns into errors).
    pub caught_inside: usize,
    pub found: Vec<Found>,
    /// Seeds the reader refused, with its message: a broken test, since mutants start from them.
    pub refused_seeds: Vec<String>,
}

impl Report {
    pub fn cases(&self) -> usize {
        self.kept + self.seeds + self.mutants
    }

    /// The one-line summary: `pcd: 305 cases (41 read, 264 refused), 0 panics, 0 hangs (...)`.
    pub fn summary(&self) -> String {
        let mut line = format!(
            "{}: {} cases ({} read, {} refused), {} panics, {} hangs",
            self.reader,
            self.cases(),
            self.read,
            self.refused,
            self.panics,
            self.hangs
        );
        if self.empty_errors > 0 {
            line += &format!(", {} empty error messages", self.empty_errors);
        }
        line +=
            &format!(" ({} kept, {} seeds, {} mutants of seed {:#x}", self.kept, self.seeds, self.mutants, self.seed);
        if self.caught_inside > 0 {
            line += &format!("; {} panics caught inside the reader", self.caught_inside);
        }
        line + ")"
    }
}

type Check = dyn Fn(&[u8]) -> Result<(), String> + Send + Sync;

/// One reader under test.
pub struct Target {
    reader: String,
    seeds: Vec<Vec<u8>>,
    text: bool,
    manifest_dir: Option<PathBuf>,
    tmp_dir: Option<PathBuf>,
    cases: Option<usize>,
    seed: Option<u64>,
    hang_after: Duration,
}

impl Target {
    /// `reader` names the reader in the report and the folders of kept and found cases.
    pub fn new(reader: &str) -> Self {
        assert!(
            !reader.is_empty() && reader.bytes().all(|b| b.is_ascii_alphanumeric() || b == b'_' || b == b'-'),
            "reader name `{reader}` must be a plain folder name"
        );
        Target {
            reader: reader.to_string(),
            seeds: Vec::new(),
            text: false,
            manifest_dir: None,
            tmp_dir: None,
            cases: None,
            seed: None,
            hang_after: HANG_AFTER,
        }
    }

    /// The test crate's `env!("CARGO_MANIFEST_DIR")` (where the search for
    /// `tests/fuzz-cases` starts) and `env!("CARGO_TARGET_TMPDIR")` (where
    /// found inputs go). Without it: the runtime `CARGO_MANIFEST_DIR` (or the
    /// working directory) and the system's temporary folder.
    pub fn dirs(mut self, manifest_dir: &str, tmp_dir: &str) -> Self {
        self.manifest_dir = Some(PathBuf::from(manifest_dir));
        self.tmp_dir = Some(PathBuf::from(tmp_dir));
        self
    }

    /// A valid input; every seed must be read.
    pub fn seed(mut self, bytes: impl Into<Vec<u8>>) -> Self {
        self.seeds.push(bytes.into());
        self
    }

    /// The inputs are text: also replace number tokens by extreme numbers.
    pub fn text(mut self) -> Self {
        self.text = true;
        self
    }

    /// Overrides `MLMAP_FUZZ_CASES`.
    pub fn cases(mut self, cases: usize) -> Self {
        self.cases = Some(cases);
        self
    }

    /// Overrides `MLMAP_FUZZ_SEED`.
    pub fn rng_seed(mut self, seed: u64) -> Self {
        self.seed = Some(seed);
        self
    }

    /// Overrides [`HANG_AFTER`] (the harness's own tests).
    pub fn hang_after(mut self, limit: Duration) -> Self {
        self.hang_after = limit;
        self
    }

    /// Runs every case, prints and logs the summary, then fails if any case
    /// panicked, hung or was refused without a message, or a seed was refused.
    pub fn run<F>(self, check: F) -> Report
    where
        F: Fn(&[u8]) -> Result<(), String> + Send + Sync + 'static,
    {
        let hang_after = self.hang_after;
        let report = self.run_report(check);
        log_summary(&report);
        let mut failures: Vec<String> = report.refused_seeds.clone();
        for f in &report.found {
            let what = match &f.outcome {
                Outcome::Panic(message) => format!("panic: {message}"),
                Outcome::Hang => format!("still running after {:?}", hang_after),
                other => format!("{other:?}"),
            };
            let saved = f.saved.as_ref().map_or("(could not be saved)".to_string(), |p| p.display().to_string());
            failures.push(format!("{}: {what}\n    input: {saved}", f.case));
        }
        assert!(
            failures.is_empty(),
            "fuzz {}: {} failures (copy a saved input to tests/fuzz-cases/{}/ to keep it):\n  {}",
            report.reader,
            failures.len(),
            report.reader,
            failures.join("\n  ")
        );
        report
    }

    /// As [`run`](Self::run), without failing or logging: the report says what happened.
    pub fn run_report<F>(self, check: F) -> Report
    where
        F: Fn(&[u8]) -> Result<(), String> + Send + Sync + 'static,
    {
        assert!(!self.seeds.is_empty(), "fuzz {}: no seeds", self.reader);
        install_panic_hook();
        let check: Arc<Check> = Arc::new(check);
        let manifest_dir =
            self.manifest_dir.clone().or_else(|| std::env::var_os("CARGO_MANIFEST_DIR").map(PathBuf::from));
        let root = repo_root(&manifest_dir.unwrap_or_else(|| std::env::current_dir().unwrap_or_default()));
        let found_dir = self.tmp_dir.clone().unwrap_or_else(std::env::temp_dir).join("fuzz-found").join(&self.reader);
        let in_flight = found_dir.join("in-flight.bin");
        let seed = self.seed.unwrap_or_else(|| env_number("MLMAP_FUZZ_SEED").unwrap_or(DEFAULT_SEED));
        let mutants =
            self.cases.unwrap_or_else(|| env_number("MLMAP_FUZZ_CASES").map_or(DEFAULT_CASES, |n| n as usize));

        let mut report = Report { reader: self.reader.clone(), seed, ..Default::default() };
        let run = |label: String, bytes: Vec<u8>, is_seed: bool, report: &mut Report| {
            let bytes = Arc::new(bytes);
            // Left behind only if the process dies during the case.
            let _ = std::fs::create_dir_all(&found_dir).and_then(|()| std::fs::write(&in_flight, &*bytes));
            let (outcome, caught, message) = run_case(&self.reader, &check, &bytes, self.hang_after);
            report.caught_inside += caught;
            match &outcome {
                Outcome::Read => report.read += 1,
                Outcome::Refused => report.refused += 1,
                Outcome::Panic(_) => report.panics += 1,
                Outcome::Hang => report.hangs += 1,
                Outcome::EmptyError => report.empty_errors += 1,
            }
            if is_seed && outcome != Outcome::Read {
                report.refused_seeds.push(format!("{label} was not read: {}", message.unwrap_or_default()));
            }
            if matches!(outcome, Outcome::Read | Outcome::Refused) {
                return;
            }
            let saved = save(&found_dir, &bytes);
            eprintln!(
                "fuzz {}: {label}: {outcome:?}; input saved as {}\n  copy it to tests/fuzz-cases/{}/ to keep it",
                self.reader,
                saved.as_ref().map_or("(not saved)".to_string(), |p| p.display().to_string()),
                self.reader
            );
            report.found.push(Found { case: label, outcome, saved });
        };

        for path in kept_cases(&root.join("tests/fuzz-cases").join(&self.reader)) {
            let bytes = std::fs::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            report.kept += 1;
            run(format!("kept case {}", path.display()), bytes, false, &mut report);
        }
        for (i, bytes) in self.seeds.iter().enumerate() {
            report.seeds += 1;
            run(format!("seed {i}"), bytes.clone(), true, &mut report);
        }
        let mutator = Mutator::new(self.seeds.clone(), self.text);
        let base = Rng::new(seed ^ fnv1a(self.reader.as_bytes())).next_u64();
        for case in 0..mutants {
            let mut rng = Rng::new(base ^ (case as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15));
            report.mutants += 1;
            run(format!("mutant {case} of seed {seed:#x}"), mutator.mutant(&mut rng), false, &mut report);
        }
        let _ = std::fs::remove_file(&in_flight);
        report
    }
}

/// Prints the summary line and appends it to `$MLMAP_FUZZ_LOG` (the test harness hides a passing test's output).
fn log_summary(report: &Report) {
    let line = report.summary();
    eprintln!("fuzz {line}");
    if let Some(log) = std::env::var_os("MLMAP_FUZZ_LOG") {
        use std::io::Write;
        if let Ok(mut f) = std::fs::OpenOptions::new().create(true).append(true).open(log) {
            let _ = writeln!(f, "{line}");
        }
    }
}

/// Runs one case on a worker thread: (outcome, panics the reader caught itself, refusal message).
fn run_case(
    reader: &str,
    check: &Arc<Check>,
    bytes: &Arc<Vec<u8>>,
    hang_after: Duration,
) -> (Outcome, usize, Option<String>) {
    let (tx, rx) = mpsc::channel();
    let (check, input) = (Arc::clone(check), Arc::clone(bytes));
    let worker = std::thread::Builder::new()
        .name(format!("{WORKER_PREFIX}{reader}"))
        .stack_size(WORKER_STACK)
        .spawn(move || {
            PANICS.with(|p| p.set(0));
            let result = catch_unwind(AssertUnwindSafe(|| check(&input)));
            let panics = PANICS.with(Cell::get);
            let last = LAST_PANIC.with(|l| l.borrow_mut().take());
            let sent = match result {
                Ok(Ok(())) => (Outcome::Read, panics, None),
                Ok(Err(m)) if m.trim().is_empty() => (Outcome::EmptyError, panics, Some(m)),
                Ok(Err(m)) => (Outcome::Refused, panics, Some(m)),
                Err(payload) => {
                    let message = last.unwrap_or_else(|| payload_text(payload.as_ref()));
                    (Outcome::Panic(message), panics.saturating_sub(1), None)
                }
            };
            let _ = tx.send(sent);
        })
        .expect("spawn a fuzz worker thread");
    match rx.recv_timeout(hang_after) {
        Ok(result) => {
            let _ = worker.join();
            result
        }
        // The worker is left running: a thread cannot be stopped, and the test fails anyway.
        Err(mpsc::RecvTimeoutError::Timeout) => (Outcome::Hang, 0, None),
        Err(mpsc::RecvTimeoutError::Disconnected) => (Outcome::Panic("the worker thread died".into()), 0, None),
    }
}

thread_local! {
    static PANICS: Cell<usize> = const { Cell::new(0) };
    static LAST_PANIC: RefCell<Option<String>> = const { RefCell::new(None) };
}

/// Panics on worker threads are recorded, not printed: a run may raise hundreds
/// (expected ones, caught by a reader, among them). Other threads keep the usual hook.
fn install_panic_hook() {
    static HOOK: Once = Once::new();
    HOOK.call_once(|| {
        let previous = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            if !std::thread::current().name().is_some_and(|n| n.starts_with(WORKER_PREFIX)) {
                return previous(info);
            }
            let at = info.location().map(|l| format!(" at {}:{}", l.file(), l.line())).unwrap_or_default();
            let message = format!("{}{at}", payload_text(info.payload()));
            PANICS.with(|p| p.set(p.get() + 1));
            LAST_PANIC.with(|l| *l.borrow_mut() = Some(message));
        }));
    });
}

fn payload_text(payload: &(dyn std::any::Any + Send)) -> String {
    payload
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "(a panic without a message)".to_string())
}

/// The first folder from `start` up that holds `tests/fuzz-cases` or `Cargo.lock`.
fn repo_root(start: &Path) -> PathBuf {
    start
        .ancestors()
        .find(|dir| dir.join("tests/fuzz-cases").is_dir() || dir.join("Cargo.lock").is_file())
        .unwrap_or(start)
        .to_path_buf()
}

/// The files of a kept-case folder, in name order (none if it does not exist).
fn kept_cases(dir: &Path) -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> =
        std::fs::read_dir(dir).into_iter().flatten().flatten().map(|e| e.path()).filter(|p| p.is_file()).collect();
    files.sort();
    files
}

fn save(dir: &Path, bytes: &[u8]) -> Option<PathBuf> {
    let path = dir.join(format!("{:016x}.bin", fnv1a(bytes)));
    std::fs::create_dir_all(dir).and_then(|()| std::fs::write(&path, bytes)).ok().map(|()| path)
}

fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| (h ^ b as u64).wrapping_mul(0x0000_0100_0000_01b3))
}

/// A decimal or `0x` hexadecimal number from the environment.
fn env_number(name: &str) -> Option<u64> {
    let text = std::env::var(name).ok()?;
    let text = text.trim();
    let parsed = match text.strip_prefix("0x") {
        Some(hex) => u64::from_str_radix(hex, 16),
        None => text.parse(),
    };
    Some(parsed.unwrap_or_else(|_| panic!("{name}={text} is not a number")))
}

/// A global allocator for fuzz test binaries that refuses any single
/// allocation above a limit. No small input justifies a gigabyte, but
/// whether the system's allocator fails such a request depends on the
/// machine's overcommit policy; refused here, it aborts the test
/// (`memory allocation of N bytes failed`) on every machine.
///
/// ```ignore
/// #[global_allocator]
/// static ALLOC: CappedAlloc = CappedAlloc::new(1 << 30);
/// ```
pub struct CappedAlloc {
    limit: usize,
}

impl CappedAlloc {
    pub const fn new(limit: usize) -> Self {
        CappedAlloc { limit }
    }
}

// SAFETY: every call is forwarded to `System` unchanged, or refused with a null pointer
// before `System` sees it, which `GlobalAlloc` allows.
unsafe impl GlobalAlloc for CappedAlloc {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if layout.size() > self.limit {
            return std::ptr::null_mut();
        }
        System.alloc(layout)
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        if layout.size() > self.limit {
            return std::ptr::null_mut();
        }
        System.alloc_zeroed(layout)
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        System.dealloc(ptr, layout)
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        if new_size > self.limit {
            return std::ptr::null_mut();
        }
        System.realloc(ptr, layout, new_size)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn panics_and_hangs_are_found_saved_and_counted() {
        let tmp = std::env::temp_dir().join(format!("mlmap-fuzz-selftest-{}", std::process::id()));
        let report = Target::new("selftest")
            .dirs("/nonexistent-manifest-dir", tmp.to_str().unwrap())
            .seed(vec![0u8; 16])
            .cases(200)
            .rng_seed(1)
            .hang_after(Duration::from_millis(200))
            .run_report(|bytes| match (bytes.len(), bytes.first()) {
                (16, Some(0)) => Ok(()),
                (_, Some(0xff)) => panic!("0xff first"),
                (0, _) => loop {
                    std::thread::sleep(Duration::from_millis(50));
                },
                (1..=15, _) => Err(String::new()),
                _ => Err("refused".into()),
            });
        assert_eq!(report.cases(), 201);
        assert_eq!(report.read + report.refused + report.panics + report.hangs + report.empty_errors, 201);
        assert!(report.refused_seeds.is_empty());
        assert!(report.panics > 0 && report.hangs > 0 && report.empty_errors > 0, "{}", report.summary());
        let panic = report.found.iter().find(|f| matches!(f.outcome, Outcome::Panic(_))).unwrap();
        let Outcome::Panic(message) = &panic.outcome else { unreachable!() };
        assert!(message.contains("0xff first") && message.contains("fuzz.rs"), "{message}");
        let saved = std::fs::read(panic.saved.as_ref().unwrap()).unwrap();
        assert_eq!(saved.first(), Some(&0xff));
        assert!(!tmp.join("fuzz-found/selftest/in-flight.bin").exists());
        std::fs::remove_dir_all(&tmp).ok();
    }

    #[test]
    fn a_refused_seed_is_reported() {
        let report = Target::new("selftest-seed").seed(b"x".to_vec()).cases(0).run_report(|_| Err("no".into()));
        assert_eq!(report.refused_seeds.len(), 1, "{report:?}");
        assert!(report.summary().starts_with("selftest-seed: 1 cases (0 read, 1 refused), 0 panics, 0 hangs"));
    }
}
