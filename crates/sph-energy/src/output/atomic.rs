//! Atomic file replacement: a failed write never leaves a half-written file, and only a regular
//! file is ever replaced (never a link, a FIFO or a device at the target).

use std::fs::{self, File};
use std::io::{self, Write};
use std::path::Path;

/// Error unless `path` is absent or a regular file (not a symlink, FIFO, device or folder).
pub fn ensure_regular_or_absent(path: &Path) -> io::Result<()> {
    match fs::symlink_metadata(path) {
        Ok(m) if !m.file_type().is_file() => Err(io::Error::new(
            io::ErrorKind::InvalidInput,
            format!(
                "{} is not a regular file ({}): refusing to replace it",
                path.display(),
                kind(&m.file_type())
            ),
        )),
        _ => Ok(()),
    }
}

/// Create `dir` if it is absent; error if it is there as anything but a real folder (a link to
/// one elsewhere included).
pub fn ensure_real_dir(dir: &Path) -> io::Result<()> {
    match fs::symlink_metadata(dir) {
        Ok(m) if m.is_dir() => Ok(()),
        Ok(m) => Err(io::Error::new(
            io::ErrorKind::InvalidInput,
            format!(
                "{} is not a folder ({}): refusing to write through it",
                dir.display(),
                kind(&m.file_type())
            ),
        )),
        Err(_) => fs::create_dir_all(dir),
    }
}

fn kind(t: &fs::FileType) -> &'static str {
    use std::os::unix::fs::FileTypeExt;
    if t.is_symlink() {
        "a symbolic link"
    } else if t.is_fifo() {
        "a FIFO"
    } else if t.is_char_device() || t.is_block_device() {
        "a device"
    } else if t.is_socket() {
        "a socket"
    } else if t.is_dir() {
        "a folder"
    } else {
        "a regular file"
    }
}

/// Write `bytes` to `path` atomically: a new temporary file in the same directory, flushed and
/// synced, then renamed over the target. A failed write leaves the previous file intact; a
/// target that is not a regular file is refused.
pub fn atomic_write(path: &Path, bytes: &[u8]) -> io::Result<()> {
    ensure_regular_or_absent(path)?;
    let dir = path.parent().unwrap_or_else(|| Path::new("."));
    let name = path
        .file_name()
        .ok_or_else(|| io::Error::new(io::ErrorKind::InvalidInput, "path has no file name"))?;
    let tmp = dir.join(format!(".{}.tmp", name.to_string_lossy()));
    // a stale temporary file (or a link put there) is removed, never written through
    if fs::symlink_metadata(&tmp).is_ok() {
        fs::remove_file(&tmp)?;
    }
    let result = (|| {
        let mut f = File::options().write(true).create_new(true).open(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = fs::remove_file(&tmp);
    }
    result
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A symlink or a FIFO at the target is refused and left as it was; the file a link points
    /// to is not touched.
    #[test]
    fn only_regular_files_are_replaced() {
        let dir = std::env::temp_dir().join(format!("sph-energy-atomic-{}", std::process::id()));
        let _ = fs::remove_dir_all(&dir);
        fs::create_dir_all(&dir).unwrap();
        let outside = dir.join("outside.txt");
        fs::write(&outside, b"keep").unwrap();
        let link = dir.join("link.txt");
        std::os::unix::fs::symlink(&outside, &link).unwrap();
        let msg = atomic_write(&link, b"new").unwrap_err().to_string();
        assert!(msg.contains("symbolic link"), "{msg}");
        assert_eq!(fs::read(&outside).unwrap(), b"keep");
        assert!(
            fs::symlink_metadata(&link)
                .unwrap()
                .file_type()
                .is_symlink()
        );
        let fifo = dir.join("fifo");
        let made = std::process::Command::new("mkfifo").arg(&fifo).status();
        if made.is_ok_and(|s| s.success()) {
            let msg = atomic_write(&fifo, b"new").unwrap_err().to_string();
            assert!(msg.contains("FIFO"), "{msg}");
        }
        let file = dir.join("file.txt");
        atomic_write(&file, b"one").unwrap();
        atomic_write(&file, b"two").unwrap();
        assert_eq!(fs::read(&file).unwrap(), b"two");
        // a link placed at the temporary name is removed, not followed
        std::os::unix::fs::symlink(&outside, dir.join(".file.txt.tmp")).unwrap();
        atomic_write(&file, b"three").unwrap();
        assert_eq!(fs::read(&outside).unwrap(), b"keep");
        let _ = fs::remove_dir_all(dir);
    }
}
