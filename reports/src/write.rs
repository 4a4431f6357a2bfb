//! Atomic writes: a report file is either complete or absent.

use std::io;
use std::path::Path;

/// Write `bytes` to `dir/name` through `dir/.name.tmp` and a rename, so an
/// interrupted run leaves no half-written file.
pub fn atomic(dir: &Path, name: &str, bytes: &[u8]) -> io::Result<()> {
    std::fs::create_dir_all(dir)?;
    let tmp = dir.join(format!(".{name}.tmp"));
    let result = std::fs::write(&tmp, bytes).and_then(|_| std::fs::rename(&tmp, dir.join(name)));
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

#[cfg(test)]
mod tests {
    #[test]
    fn writes_whole_files_and_leaves_no_temporary() {
        let dir = std::env::temp_dir().join(format!("s40-write-{}", std::process::id()));
        super::atomic(&dir, "a.txt", b"hello").unwrap();
        assert_eq!(std::fs::read(dir.join("a.txt")).unwrap(), b"hello");
        assert!(!dir.join(".a.txt.tmp").exists());
        // A failing write (the target is a directory) leaves nothing behind.
        std::fs::create_dir_all(dir.join("d")).unwrap();
        assert!(super::atomic(&dir, "d", b"x").is_err());
        assert!(!dir.join(".d.tmp").exists());
    }
}
