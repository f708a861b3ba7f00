//! Atomic file replacement: write a temporary file in the destination's
//! folder, flush it to disk, then rename it over the destination. A crash
//! or an error part-way leaves the old file (or none), never a truncated
//! mesh; the temporary file is removed on error.
//!
//! A destination that exists and is not a regular file (`/dev/null`, a
//! FIFO, a terminal) is written in place: renaming over it would replace
//! the device node with a regular file (as root, `uts pack -o /dev/null`
//! turned the machine's `/dev/null` into a file that later readers, such
//! as cargo's rustc probe, read back as stray text).

use std::io::Write;
use std::path::Path;

/// Writes `bytes` to `path` atomically (same-folder temporary + rename),
/// or in place when `path` exists and is not a regular file.
pub fn write_atomically(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    if let Ok(meta) = std::fs::metadata(path) {
        if !meta.is_file() && !meta.is_dir() {
            let mut f = std::fs::OpenOptions::new().write(true).open(path)?;
            f.write_all(bytes)?;
            return f.flush();
        }
    }
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let mut builder = tempfile::Builder::new();
    builder.prefix(".uts-write-").suffix(".tmp");
    // A temporary file is private (0600) by default; the result is an
    // ordinary output, so it gets what a plain create would give (0666
    // less the umask), or the permissions of the file it replaces.
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        builder.permissions(std::fs::Permissions::from_mode(0o666));
    }
    let mut tmp = builder.tempfile_in(dir)?;
    if let Ok(meta) = std::fs::metadata(path) {
        if meta.is_file() {
            tmp.as_file().set_permissions(meta.permissions())?;
        }
    }
    tmp.write_all(bytes)?;
    tmp.as_file().sync_all()?;
    tmp.persist(path).map_err(|e| e.error)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn replaces_existing_file_and_leaves_no_temporary() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("m.ply");
        std::fs::write(&p, b"old").unwrap();
        write_atomically(&p, b"new contents").unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"new contents");
        let names: Vec<_> = std::fs::read_dir(dir.path()).unwrap().collect();
        assert_eq!(names.len(), 1);
    }

    #[cfg(unix)]
    #[test]
    fn a_device_is_written_in_place_not_replaced() {
        use std::os::unix::fs::FileTypeExt;
        let null = Path::new("/dev/null");
        if !std::fs::metadata(null).is_ok_and(|m| m.file_type().is_char_device()) {
            eprintln!("skipped: /dev/null is not a character device on this machine");
            return;
        }
        write_atomically(null, b"discarded").unwrap();
        let t = std::fs::metadata(null).unwrap().file_type();
        assert!(t.is_char_device(), "/dev/null was replaced: {t:?}");
    }

    #[cfg(unix)]
    #[test]
    fn a_new_file_is_not_private_and_a_replaced_one_keeps_its_mode() {
        use std::os::unix::fs::PermissionsExt;
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("new.ply");
        write_atomically(&p, b"x").unwrap();
        // Whatever the umask, a plain create is never narrower than the
        // umask allows; the old code gave 0600 under the usual 022.
        let created = std::fs::File::create(dir.path().join("plain")).unwrap();
        let plain = created.metadata().unwrap().permissions().mode() & 0o777;
        let mode = std::fs::metadata(&p).unwrap().permissions().mode() & 0o777;
        assert_eq!(
            mode, plain,
            "new file mode {mode:o}, a plain create gives {plain:o}"
        );
        let q = dir.path().join("old.ply");
        std::fs::write(&q, b"old").unwrap();
        std::fs::set_permissions(&q, std::fs::Permissions::from_mode(0o640)).unwrap();
        write_atomically(&q, b"new").unwrap();
        let mode = std::fs::metadata(&q).unwrap().permissions().mode() & 0o777;
        assert_eq!(mode, 0o640);
    }

    #[test]
    fn a_directory_is_an_error() {
        let dir = tempfile::tempdir().unwrap();
        assert!(write_atomically(dir.path(), b"x").is_err());
        assert!(dir.path().is_dir());
    }

    #[test]
    fn missing_folder_is_an_error_not_a_panic() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("no/such/folder/m.ply");
        assert!(write_atomically(&p, b"x").is_err());
    }
}
