//! Safe output files: atomic writes, staged publication of a run's files, and a lock.
//!
//! - [`write_atomic`] writes a file to a fresh temporary file in the same folder (created with
//!   `create_new`, so it never opens an existing file or follows a link) and renames it into
//!   place. A symbolic link at the target is replaced by the file; its target is never written.
//! - [`prepare_dir`] checks an output folder before any work: a file in its place, a symbolic
//!   link (dangling or not) or a folder that cannot be written is refused with a sentence
//!   naming the path ([`ReportError::Output`]).
//! - [`Staging`] collects a run's files in a fresh hidden folder inside the output folder and
//!   publishes them together: under the lock file [`LOCK_NAME`] (created with `create_new`) it
//!   checks every target and only then renames each file into place. A failure before the
//!   renames leaves the old files untouched; the staging folder is removed in every case.

use std::fs::{self, File, OpenOptions};
use std::io::{self, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};

use super::csv::csv_string;
use super::error::{io_error, ReportError};
use super::figures::{figure_svgs, FigureParams};
use super::replay::{replay_html, ReplayParams};
use crane_runtime::model::CraneModel;
use crane_runtime::simulate::Trajectory;

/// Name of the lock file that a run holds in its output folder while publishing.
pub const LOCK_NAME: &str = ".crane.lock";

/// Prefix of the staging folders and temporary files (hidden, removed after use).
pub const TEMP_PREFIX: &str = ".crane-tmp-";

/// How long [`Staging::publish`] waits for another run's lock before giving up.
const LOCK_WAIT: Duration = Duration::from_secs(5);

/// A name unique within this process and, through the process id, across processes.
fn unique_name(what: &str) -> String {
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    format!("{TEMP_PREFIX}{what}-{}-{n}", std::process::id())
}

fn output(msg: String) -> ReportError {
    ReportError::Output(msg)
}

/// Checks that `dir` can hold output files, creating it (with its parents) if missing.
///
/// Refused, with a sentence naming the path: a file or anything else that is not a folder in
/// its place, a symbolic link (a dangling one included; outputs are never written through a
/// link), a folder in which a file cannot be created.
pub fn prepare_dir(dir: &Path) -> Result<(), ReportError> {
    let shown = dir.display();
    match fs::symlink_metadata(dir) {
        Ok(m) if m.file_type().is_symlink() => {
            return Err(output(if fs::metadata(dir).is_err() {
                format!("the output folder {shown} is a dangling symbolic link; remove it or choose another folder")
            } else {
                format!("the output folder {shown} is a symbolic link; outputs are never written through a link, so give the real folder")
            }))
        }
        Ok(m) if !m.is_dir() => {
            return Err(output(format!(
                "the output folder {shown} exists and is not a folder"
            )))
        }
        Ok(_) => {}
        Err(e) if e.kind() == io::ErrorKind::NotFound => {
            fs::create_dir_all(dir)
                .map_err(|e| output(format!("cannot create the output folder {shown}: {e}")))?;
        }
        Err(e) => {
            return Err(output(format!(
                "cannot inspect the output folder {shown}: {e}"
            )))
        }
    }
    let probe = dir.join(unique_name("probe"));
    match OpenOptions::new().write(true).create_new(true).open(&probe) {
        Ok(f) => {
            drop(f);
            let _ = fs::remove_file(&probe);
            Ok(())
        }
        Err(e) => Err(output(format!(
            "the output folder {shown} is not writable: {e}"
        ))),
    }
}

/// Checks, before any work, that a single file can later be written at `path` by
/// [`write_atomic`]: its folder exists and is writable, and `path` is not a folder.
pub fn check_file_target(path: &Path) -> Result<(), ReportError> {
    let shown = path.display();
    if path.file_name().is_none() {
        return Err(output(format!("{shown} does not name a file")));
    }
    if fs::symlink_metadata(path).is_ok_and(|m| m.is_dir()) {
        return Err(output(format!("{shown} is a folder, not a file")));
    }
    let parent = parent_of(path);
    match fs::metadata(parent) {
        Ok(m) if m.is_dir() => {}
        Ok(_) => {
            return Err(output(format!(
                "cannot write {shown}: {} is not a folder",
                parent.display()
            )))
        }
        Err(e) => {
            return Err(output(format!(
                "cannot write {shown}: its folder {} cannot be used: {e}",
                parent.display()
            )))
        }
    }
    let probe = parent.join(unique_name("probe"));
    match OpenOptions::new().write(true).create_new(true).open(&probe) {
        Ok(f) => {
            drop(f);
            let _ = fs::remove_file(&probe);
            Ok(())
        }
        Err(e) => Err(output(format!(
            "cannot write {shown}: its folder {} is not writable: {e}",
            parent.display()
        ))),
    }
}

/// The folder of `path` (`.` for a bare file name).
fn parent_of(path: &Path) -> &Path {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    }
}

/// Writes `bytes` to a new file at `path` that nothing else can have opened.
fn write_new(path: &Path, bytes: &[u8]) -> Result<(), ReportError> {
    let mut f: File = OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(path)
        .map_err(|e| io_error(path, e))?;
    f.write_all(bytes).map_err(|e| io_error(path, e))
}

/// Writes `bytes` to `path` through a temporary file in the same folder, renamed into place:
/// a reader sees the old file or the new one, never a part. A symbolic link at `path` is
/// replaced, never written through; a folder at `path` is an error.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), ReportError> {
    if fs::symlink_metadata(path).is_ok_and(|m| m.is_dir()) {
        return Err(output(format!(
            "cannot write {}: it is a folder",
            path.display()
        )));
    }
    let tmp = parent_of(path).join(unique_name("file"));
    let result =
        write_new(&tmp, bytes).and_then(|()| fs::rename(&tmp, path).map_err(|e| io_error(path, e)));
    if result.is_err() {
        let _ = fs::remove_file(&tmp);
    }
    result
}

/// The lock of an output folder, removed when dropped.
struct Lock(PathBuf);

impl Lock {
    fn acquire(dir: &Path, wait: Duration) -> Result<Self, ReportError> {
        let path = dir.join(LOCK_NAME);
        let start = Instant::now();
        loop {
            match OpenOptions::new().write(true).create_new(true).open(&path) {
                Ok(mut f) => {
                    let _ = writeln!(f, "{}", std::process::id());
                    return Ok(Lock(path));
                }
                Err(e) if e.kind() == io::ErrorKind::AlreadyExists => {
                    if start.elapsed() >= wait {
                        return Err(ReportError::Busy(format!(
                            "another run is publishing into {} (its lock file {} exists); \
                             wait for it, or remove the lock file if no run is active",
                            dir.display(),
                            path.display()
                        )));
                    }
                    std::thread::sleep(Duration::from_millis(20));
                }
                Err(e) => return Err(io_error(&path, e)),
            }
        }
    }
}

impl Drop for Lock {
    fn drop(&mut self) {
        let _ = fs::remove_file(&self.0);
    }
}

/// A run's files, written into a fresh staging folder inside the output folder and published
/// together by [`publish`](Self::publish). Dropping it removes the staging folder.
#[derive(Debug)]
pub struct Staging {
    dir: PathBuf,
    path: PathBuf,
    names: Vec<String>,
}

impl Staging {
    /// Checks the output folder `dir` ([`prepare_dir`]) and creates the staging folder in it.
    pub fn new(dir: &Path) -> Result<Self, ReportError> {
        prepare_dir(dir)?;
        let path = dir.join(unique_name("stage"));
        fs::create_dir(&path).map_err(|e| io_error(&path, e))?;
        Ok(Self {
            dir: dir.to_path_buf(),
            path,
            names: Vec::new(),
        })
    }

    /// The output folder the files will be published into.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Stages the file `name` (a plain file name) with `bytes`.
    pub fn write(&mut self, name: &str, bytes: &[u8]) -> Result<(), ReportError> {
        let plain = !name.is_empty()
            && !name.starts_with('.')
            && Path::new(name).file_name().is_some_and(|n| n == name);
        if !plain {
            return Err(ReportError::BadParameter(format!(
                "output file name `{name}` must be a plain, non-hidden file name"
            )));
        }
        if self.names.iter().any(|n| n == name) {
            return Err(ReportError::BadParameter(format!(
                "output file `{name}` is staged twice"
            )));
        }
        write_new(&self.path.join(name), bytes)?;
        self.names.push(name.to_string());
        Ok(())
    }

    /// Stages a run's CSV `<stem>.csv` and its figures (see
    /// [`write_figures`](super::figures::write_figures)); returns the final paths, CSV first.
    pub fn run_outputs<const NX: usize, const NU: usize>(
        &mut self,
        traj: &Trajectory<NX, NU>,
        stem: &str,
        figures: &FigureParams,
    ) -> Result<Vec<PathBuf>, ReportError> {
        let csv = csv_string(traj)?;
        let svgs = figure_svgs(traj, stem, figures)?;
        let mut paths = Vec::with_capacity(1 + svgs.len());
        let name = format!("{stem}.csv");
        self.write(&name, csv.as_bytes())?;
        paths.push(self.dir.join(name));
        for (name, svg) in svgs {
            self.write(&name, svg.as_bytes())?;
            paths.push(self.dir.join(name));
        }
        Ok(paths)
    }

    /// Stages every file of a run of the model `M`: [`run_outputs`](Self::run_outputs) with the
    /// model's units and a time axis fitted to the motion ([`FigureParams::for_model`]), then
    /// the replay [`replay`](Self::replay); returns the final paths, CSV first, page last.
    pub fn run_outputs_of<M, const NQ: usize, const NX: usize, const NU: usize>(
        &mut self,
        params: &M::Params,
        traj: &Trajectory<NX, NU>,
        stem: &str,
    ) -> Result<Vec<PathBuf>, ReportError>
    where
        M: CraneModel<NQ, NX, NU>,
    {
        let mut paths = self.run_outputs(traj, stem, &FigureParams::for_model(M::info()))?;
        paths.extend(self.replay::<M, NQ, NX, NU>(params, traj, stem)?);
        Ok(paths)
    }

    /// Stages the replay page `<stem>.html` of a run of the model `M` (see
    /// [`replay_html`]; the named points are evaluated with the plant parameters `params`) and
    /// returns its final path; `None` for a model without named points.
    pub fn replay<M, const NQ: usize, const NX: usize, const NU: usize>(
        &mut self,
        params: &M::Params,
        traj: &Trajectory<NX, NU>,
        stem: &str,
    ) -> Result<Option<PathBuf>, ReportError>
    where
        M: CraneModel<NQ, NX, NU>,
    {
        if M::info().points.is_empty() {
            return Ok(None);
        }
        let title = format!("{} {}: replay", traj.model, traj.test);
        let html = replay_html::<M, NQ, NX, NU>(
            params,
            &title,
            &[("run", traj)],
            &ReplayParams::default(),
        )?;
        let name = format!("{stem}.html");
        self.write(&name, html.as_bytes())?;
        Ok(Some(self.dir.join(name)))
    }

    /// Publishes every staged file: takes the folder's lock, checks that no target is a
    /// folder, then renames each file into place (a symbolic link at a target is replaced,
    /// not followed). Returns the published paths in staging order.
    pub fn publish(self) -> Result<Vec<PathBuf>, ReportError> {
        self.publish_within(LOCK_WAIT)
    }

    /// As [`publish`](Self::publish), waiting at most `wait` for another run's lock
    /// ([`ReportError::Busy`] after that).
    pub fn publish_within(self, wait: Duration) -> Result<Vec<PathBuf>, ReportError> {
        let _lock = Lock::acquire(&self.dir, wait)?;
        let targets: Vec<PathBuf> = self.names.iter().map(|n| self.dir.join(n)).collect();
        for t in &targets {
            if fs::symlink_metadata(t).is_ok_and(|m| m.is_dir()) {
                return Err(output(format!(
                    "cannot replace {}: it is a folder",
                    t.display()
                )));
            }
        }
        for (name, target) in self.names.iter().zip(&targets) {
            fs::rename(self.path.join(name), target).map_err(|e| io_error(target, e))?;
        }
        Ok(targets)
    }
}

impl Drop for Staging {
    fn drop(&mut self) {
        let _ = fs::remove_dir_all(&self.path);
    }
}
