//! Report folders and atomic writes: a report file is either complete or
//! absent, and a folder is written by one run at a time.
//!
//! Every file goes through a temporary file whose name is unique to the
//! process and the write (`.NAME.PID.N.tmp`), then a rename, so two runs never
//! share a temporary file and an interrupted run leaves no half-written file.
//! [`ReportDir::claim`] takes an advisory lock on `DIR/.s40-report.lock`
//! (the OS releases it if the process dies); a second run asking for the same
//! folder is refused while the first holds it, and the run that takes it
//! removes the temporary files of processes that no longer run.

use std::fs::File;
use std::io::{self, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// The lock file's name inside a report folder.
pub const LOCK_NAME: &str = ".s40-report.lock";

/// A temporary path for `name` in `dir`, unique to this process and call.
fn temp_path(dir: &Path, name: &str) -> PathBuf {
    static NEXT: AtomicU64 = AtomicU64::new(0);
    let n = NEXT.fetch_add(1, Ordering::Relaxed);
    dir.join(format!(".{name}.{}.{n}.tmp", std::process::id()))
}

/// The process id in a temporary file's name (`.NAME.PID.N.tmp`).
fn temp_pid(name: &str) -> Option<u32> {
    let rest = name.strip_prefix('.')?.strip_suffix(".tmp")?;
    let mut parts = rest.rsplitn(3, '.');
    let (n, pid) = (parts.next()?, parts.next()?);
    parts.next()?;
    n.parse::<u64>().ok()?;
    pid.parse().ok()
}

/// True unless process `pid` is known to have ended.
fn alive(pid: u32) -> bool {
    if cfg!(target_os = "linux") {
        Path::new("/proc").join(pid.to_string()).exists()
    } else {
        true
    }
}

/// Remove the temporary files that processes no longer running left in
/// `dir` (a run killed with SIGKILL cannot remove its own).
fn remove_dead_temps(dir: &Path) {
    let Ok(entries) = std::fs::read_dir(dir) else { return };
    for e in entries.flatten() {
        let name = e.file_name().to_string_lossy().into_owned();
        if temp_pid(&name).is_some_and(|pid| pid != std::process::id() && !alive(pid)) {
            let _ = std::fs::remove_file(e.path());
        }
    }
}

/// An I/O error with the path it concerns in its message.
fn at(path: &Path, e: io::Error) -> io::Error {
    io::Error::new(e.kind(), format!("{}: {e}", path.display()))
}

/// Write `bytes` to `dir/name` through a unique temporary file and a
/// rename, so an interrupted run leaves no half-written file. Errors name
/// the path.
pub fn atomic(dir: &Path, name: &str, bytes: &[u8]) -> io::Result<()> {
    std::fs::create_dir_all(dir).map_err(|e| at(dir, e))?;
    let mut t = TempFile::create(dir, name)?;
    t.file.write_all(bytes).map_err(|e| at(&t.tmp, e))?;
    t.commit()
}

/// A file being written: complete under its name after [`TempFile::commit`],
/// removed if dropped before.
#[derive(Debug)]
pub struct TempFile {
    file: File,
    tmp: PathBuf,
    dest: PathBuf,
    done: bool,
}

impl TempFile {
    /// Start writing `dir/name`.
    pub fn create(dir: &Path, name: &str) -> io::Result<TempFile> {
        let tmp = temp_path(dir, name);
        let file = File::create(&tmp).map_err(|e| at(&tmp, e))?;
        Ok(TempFile { file, tmp, dest: dir.join(name), done: false })
    }

    /// The file to write into.
    pub fn file(&mut self) -> &mut File {
        &mut self.file
    }

    /// A second handle on the file (for a buffered writer that owns one).
    pub fn handle(&self) -> io::Result<File> {
        self.file.try_clone().map_err(|e| at(&self.tmp, e))
    }

    /// Flush to disk and rename into place.
    pub fn commit(mut self) -> io::Result<()> {
        self.file.sync_all().map_err(|e| at(&self.tmp, e))?;
        std::fs::rename(&self.tmp, &self.dest).map_err(|e| at(&self.dest, e))?;
        self.done = true;
        Ok(())
    }
}

impl Drop for TempFile {
    fn drop(&mut self) {
        if !self.done {
            let _ = std::fs::remove_file(&self.tmp);
        }
    }
}

/// A report folder this run holds; released (and its lock file removed)
/// when dropped, and removed too if this run created it and wrote nothing
/// into it (a run refused after the claim leaves no empty folder).
#[derive(Debug)]
pub struct ReportDir {
    path: PathBuf,
    lock: File,
    created: bool,
}

impl ReportDir {
    /// Create `path` if needed and take it for this run. Refused, naming the
    /// folder, while another run holds it.
    pub fn claim(path: &Path) -> io::Result<ReportDir> {
        let created = !path.exists();
        if path.exists() && !path.is_dir() {
            return Err(io::Error::new(io::ErrorKind::AlreadyExists, format!("{}: a file, not a folder; choose a folder for the report", path.display())));
        }
        std::fs::create_dir_all(path).map_err(|e| at(path, e))?;
        let lock_path = path.join(LOCK_NAME);
        loop {
            let lock = File::options().create(true).truncate(false).write(true).open(&lock_path).map_err(|e| at(&lock_path, e))?;
            match lock.try_lock() {
                Ok(()) => {}
                Err(std::fs::TryLockError::WouldBlock) => {
                    return Err(io::Error::new(
                        io::ErrorKind::ResourceBusy,
                        format!("{}: another s40 run is writing a report into this folder; wait for it or choose another", path.display()),
                    ))
                }
                Err(std::fs::TryLockError::Error(e)) => return Err(at(&lock_path, e)),
            }
            // The holder before us may have removed the file after we opened
            // it: the lock then guards nothing, so open the new one.
            if same_file(&lock, &lock_path) {
                remove_dead_temps(path);
                return Ok(ReportDir { path: path.to_path_buf(), lock, created });
            }
        }
    }

    /// The folder.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Write `name` in the folder atomically.
    pub fn write(&self, name: &str, bytes: &[u8]) -> io::Result<()> {
        atomic(&self.path, name, bytes)
    }

    /// Start streaming `name` into the folder.
    pub fn temp(&self, name: &str) -> io::Result<TempFile> {
        TempFile::create(&self.path, name)
    }
}

impl Drop for ReportDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(self.path.join(LOCK_NAME));
        let _ = self.lock.unlock();
        if self.created {
            // Fails, as it should, unless the folder is empty.
            let _ = std::fs::remove_dir(&self.path);
        }
    }
}

#[cfg(unix)]
fn same_file(f: &File, path: &Path) -> bool {
    use std::os::unix::fs::MetadataExt;
    match (f.metadata(), std::fs::metadata(path)) {
        (Ok(a), Ok(b)) => a.ino() == b.ino() && a.dev() == b.dev(),
        _ => false,
    }
}

#[cfg(not(unix))]
fn same_file(_: &File, path: &Path) -> bool {
    path.exists()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("s40-write-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        dir
    }

    fn leftovers(dir: &Path) -> Vec<String> {
        std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).filter(|n| n.ends_with(".tmp")).collect()
    }

    #[test]
    fn writes_whole_files_and_leaves_no_temporary() {
        let dir = scratch("atomic");
        atomic(&dir, "a.txt", b"hello").unwrap();
        assert_eq!(std::fs::read(dir.join("a.txt")).unwrap(), b"hello");
        // A failing write (the target is a directory) leaves nothing behind
        // and names the path.
        std::fs::create_dir_all(dir.join("d")).unwrap();
        let e = atomic(&dir, "d", b"x").unwrap_err();
        assert!(e.to_string().contains(&dir.join("d").display().to_string()), "{e}");
        assert!(leftovers(&dir).is_empty(), "{:?}", leftovers(&dir));
    }

    /// Claiming a folder removes the temporary files of processes that
    /// ended, and keeps a live process's.
    #[test]
    fn a_claim_removes_what_dead_runs_left() {
        let dir = scratch("dead");
        std::fs::create_dir_all(&dir).unwrap();
        let dead = format!(".trace.json.{}.0.tmp", u32::MAX - 1);
        let live = format!(".ports.png.{}.7.tmp", std::process::id());
        for n in [&dead, &live, &".notes.tmp".to_string()] {
            std::fs::write(dir.join(n), b"x").unwrap();
        }
        assert_eq!(temp_pid(&dead), Some(u32::MAX - 1));
        assert_eq!(temp_pid(".notes.tmp"), None);
        let claimed = ReportDir::claim(&dir).unwrap();
        let mut left = leftovers(&dir);
        left.sort();
        assert_eq!(left, vec![".notes.tmp".to_string(), live]);
        drop(claimed);
    }

    #[test]
    fn a_dropped_temp_file_is_removed() {
        let dir = scratch("temp");
        std::fs::create_dir_all(&dir).unwrap();
        let mut t = TempFile::create(&dir, "trace.json").unwrap();
        t.file().write_all(b"{").unwrap();
        drop(t);
        assert!(leftovers(&dir).is_empty());
        assert!(!dir.join("trace.json").exists());
    }

    #[test]
    fn temporary_names_differ_between_writes() {
        let dir = scratch("names");
        assert_ne!(temp_path(&dir, "a"), temp_path(&dir, "a"));
    }

    #[test]
    fn a_folder_is_one_run_s() {
        let dir = scratch("lock");
        let held = ReportDir::claim(&dir).unwrap();
        // A second claim takes its own file handle, so the OS lock refuses it
        // as it would another process.
        let e = ReportDir::claim(&dir).unwrap_err();
        assert!(e.to_string().contains("another s40 run"), "{e}");
        drop(held);
        assert!(!dir.join(LOCK_NAME).exists());
        ReportDir::claim(&dir).unwrap();
    }
}

/// A stream into a report file, plain or gzip-compressed (`trace.json.gz`,
/// which Perfetto opens as it is).
#[derive(Debug)]
pub enum Stream {
    /// Plain bytes.
    Plain(io::BufWriter<File>),
    /// Gzip.
    Gzip(flate2::write::GzEncoder<io::BufWriter<File>>),
}

impl Stream {
    /// A stream into `file`, compressed when `gzip`.
    pub fn new(file: File, gzip: bool) -> Stream {
        let w = io::BufWriter::new(file);
        if gzip {
            Stream::Gzip(flate2::write::GzEncoder::new(w, flate2::Compression::default()))
        } else {
            Stream::Plain(w)
        }
    }

    /// Write what is left (the gzip trailer) and flush.
    pub fn close(self) -> io::Result<()> {
        match self {
            Stream::Plain(mut w) => w.flush(),
            Stream::Gzip(g) => g.finish()?.flush(),
        }
    }
}

impl Write for Stream {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        match self {
            Stream::Plain(w) => w.write(buf),
            Stream::Gzip(g) => g.write(buf),
        }
    }

    fn flush(&mut self) -> io::Result<()> {
        match self {
            Stream::Plain(w) => w.flush(),
            Stream::Gzip(g) => g.flush(),
        }
    }
}
