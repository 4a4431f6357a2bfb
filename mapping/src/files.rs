//! Reading input files with bounds: only regular files, at most
//! [`MAX_FILE_BYTES`], so a device node, a FIFO or a huge file is refused
//! with a clear error instead of hanging or filling memory.

use std::io::{self, Read};
use std::path::Path;

/// The largest input file s40 reads (64 MiB: far more than any program,
/// placement, scenario, profile or image it takes).
pub const MAX_FILE_BYTES: u64 = 64 << 20;

/// The bytes of the regular file `path`, refusing anything else and
/// anything over [`MAX_FILE_BYTES`]. The error's message says which.
pub fn read_bytes(path: &Path) -> io::Result<Vec<u8>> {
    let meta = std::fs::metadata(path)?;
    if meta.is_dir() {
        return Err(io::Error::new(io::ErrorKind::InvalidInput, "is a folder, not a file"));
    }
    if !meta.is_file() {
        return Err(io::Error::new(io::ErrorKind::InvalidInput, "not a regular file (a device, FIFO or socket)"));
    }
    let too_big = || io::Error::new(io::ErrorKind::InvalidInput, format!("larger than {} MiB, the most s40 reads", MAX_FILE_BYTES >> 20));
    if meta.len() > MAX_FILE_BYTES {
        return Err(too_big());
    }
    let mut bytes = Vec::with_capacity(meta.len() as usize);
    std::fs::File::open(path)?.take(MAX_FILE_BYTES + 1).read_to_end(&mut bytes)?;
    if bytes.len() as u64 > MAX_FILE_BYTES {
        return Err(too_big());
    }
    Ok(bytes)
}

/// The text of `path`, as [`read_bytes`] reads it, which must be UTF-8.
pub fn read_text(path: &Path) -> io::Result<String> {
    String::from_utf8(read_bytes(path)?).map_err(|e| io::Error::new(io::ErrorKind::InvalidData, format!("not UTF-8 text (byte {})", e.utf8_error().valid_up_to())))
}

/// `path` with `.` and `name/..` taken out, as messages name it
/// (`scenarios/sweeps/../stereo/a.json` is `scenarios/stereo/a.json`); a
/// leading `..` stays. Lexical: a symbolic link on the way is not followed.
pub fn tidy(path: &Path) -> std::path::PathBuf {
    use std::path::Component;
    let mut out: Vec<Component<'_>> = vec![];
    for c in path.components() {
        match c {
            Component::CurDir => {}
            Component::ParentDir if matches!(out.last(), Some(Component::Normal(_))) => {
                out.pop();
            }
            other => out.push(other),
        }
    }
    match out.is_empty() {
        true => std::path::PathBuf::from("."),
        false => out.iter().collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tidy_takes_out_what_goes_back() {
        assert_eq!(tidy(Path::new("scenarios/sweeps/../stereo/./a.json")), Path::new("scenarios/stereo/a.json"));
        assert_eq!(tidy(Path::new("../a/../../b")), Path::new("../../b"));
        assert_eq!(tidy(Path::new("/x/../y")), Path::new("/y"));
        assert_eq!(tidy(Path::new("a/..")), Path::new("."));
    }

    #[test]
    fn refuses_what_is_not_a_regular_file() {
        let e = read_bytes(Path::new("/dev/zero")).unwrap_err();
        assert!(e.to_string().contains("not a regular file"), "{e}");
        let e = read_bytes(Path::new("/")).unwrap_err();
        assert!(e.to_string().contains("folder"), "{e}");
        let dir = std::env::temp_dir().join(format!("s40-files-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("bad.txt"), [b'a', 0xFF]).unwrap();
        let e = read_text(&dir.join("bad.txt")).unwrap_err();
        assert!(e.to_string().contains("not UTF-8"), "{e}");
        std::fs::write(dir.join("ok.txt"), "ok").unwrap();
        assert_eq!(read_text(&dir.join("ok.txt")).unwrap(), "ok");
    }
}
