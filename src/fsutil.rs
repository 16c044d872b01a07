//! Opening the files a writer keeps beside its output — a results table's
//! `.NAME.parquet.lock` lock and the `.NAME.tmp-PID` temporary names of tables, parts and
//! traces — so that whatever else stands under those names (a symlink planted to another
//! file, a folder, a FIFO, a second hard link of a table) is refused or put aside, never
//! followed, written or truncated.
//!
//! A symlink is never followed: on Linux with glibc the opens carry `O_NOFOLLOW`; everywhere
//! a name is first created with `O_CREAT | O_EXCL` (which fails on any symlink, POSIX says),
//! and a file found in place is checked before it is opened and compared with what was opened.

use std::fs::{File, Metadata, OpenOptions};
use std::io::ErrorKind;
use std::path::Path;

/// The most bytes a file name may have on the file systems a sweep writes to (Linux's
/// `NAME_MAX`, and most others').
pub const FILE_NAME_MAX: usize = 255;

/// Why a lock file was not opened.
#[derive(Debug)]
pub enum LockFileError {
    /// Something other than a regular file of one link stands under the lock's name: what it
    /// is, in words ("a symbolic link to notes").
    NotPlain(String),
    /// The file system refused (a read-only folder, a full disk, …).
    Io(std::io::Error),
}

/// How often the opens look again when the name changed between a look and an open.
const RETRIES: usize = 3;

/// Opens the lock file `path` to read and write: created when missing, never through a
/// symlink, never truncated. Anything but a regular file of one link under that name is
/// [`LockFileError::NotPlain`]; it is left as it is.
pub fn open_lock(path: &Path) -> Result<File, LockFileError> {
    let mut denied = None;
    for _ in 0..RETRIES {
        match no_follow(File::options().read(true).write(true).create_new(true)).open(path) {
            Ok(file) => return Ok(file),
            Err(e) if e.kind() == ErrorKind::AlreadyExists => {}
            // A folder that cannot be written may still hold a lock file that can.
            Err(e)
                if matches!(
                    e.kind(),
                    ErrorKind::PermissionDenied | ErrorKind::ReadOnlyFilesystem
                ) =>
            {
                denied = Some(e);
            }
            Err(e) => return Err(LockFileError::Io(e)),
        }
        // Looked at before it is opened: opening a FIFO blocks, opening a device acts.
        let before = match std::fs::symlink_metadata(path) {
            Ok(m) => m,
            Err(e) if e.kind() == ErrorKind::NotFound => match denied.take() {
                Some(denied) => return Err(LockFileError::Io(denied)),
                None => continue,
            },
            Err(e) => return Err(LockFileError::Io(e)),
        };
        plain(path, &before)?;
        match no_follow(File::options().read(true).write(true)).open(path) {
            Ok(file) => {
                let opened = file.metadata().map_err(LockFileError::Io)?;
                plain(path, &opened)?;
                if !same_file(&before, &opened) {
                    return Err(LockFileError::NotPlain(
                        "a file replaced while it was opened".into(),
                    ));
                }
                return Ok(file);
            }
            Err(e) if e.kind() == ErrorKind::NotFound => continue,
            Err(e) => {
                // O_NOFOLLOW's refusal (ELOOP) says less than what stands there now.
                if let Ok(now) = std::fs::symlink_metadata(path) {
                    plain(path, &now)?;
                }
                return Err(LockFileError::Io(e));
            }
        }
    }
    Err(LockFileError::NotPlain(
        "a name that kept changing while it was opened".into(),
    ))
}

/// Whether the name `path` still stands for the open `file`: a lock taken on a file that its
/// last holder removed in the meantime is a lock on nothing.
pub fn still_named(path: &Path, file: &File) -> bool {
    match (std::fs::symlink_metadata(path), file.metadata()) {
        (Ok(named), Ok(opened)) => same_file(&named, &opened),
        _ => false,
    }
}

/// Creates the temporary file `path` (a name of this process's own, `.NAME.tmp-PID`) to
/// write: whatever already stands under that name — a killed run's leftover under a reused
/// process id, or a planted symlink — is removed (the name, never what a link points to)
/// and the file made anew, never opened through a symlink or truncated.
pub fn create_temporary(path: &Path) -> std::io::Result<File> {
    let mut last = None;
    for _ in 0..RETRIES {
        match no_follow(File::options().write(true).create_new(true)).open(path) {
            Ok(file) => return Ok(file),
            Err(e) if e.kind() == ErrorKind::AlreadyExists => {
                match std::fs::remove_file(path) {
                    Ok(()) => {}
                    Err(r) if r.kind() == ErrorKind::NotFound => {}
                    // A folder of that name, say: the name cannot be had.
                    Err(_) => return Err(e),
                }
                last = Some(e);
            }
            Err(e) => return Err(e),
        }
    }
    Err(last.unwrap_or_else(|| std::io::Error::from(ErrorKind::AlreadyExists)))
}

/// Whether the lock's name `path` is free or holds a plain lock file, looked at without
/// opening it: for a command that takes the lock only after long work.
pub fn check_lock(path: &Path) -> Result<(), LockFileError> {
    match std::fs::symlink_metadata(path) {
        Ok(m) => plain(path, &m),
        Err(e) if e.kind() == ErrorKind::NotFound => Ok(()),
        Err(e) => Err(LockFileError::Io(e)),
    }
}

/// `options` with `O_NOFOLLOW` where the platform's constant is at hand (Linux with glibc,
/// where `libc` is a dependency); elsewhere `create_new` and the checks around the opens
/// stand in for it.
fn no_follow(options: &mut OpenOptions) -> &mut OpenOptions {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    {
        use std::os::unix::fs::OpenOptionsExt as _;
        options.custom_flags(libc::O_NOFOLLOW);
    }
    options
}

/// Whether `m`, of the file under the lock's name `path`, is a regular file of one link.
fn plain(path: &Path, m: &Metadata) -> Result<(), LockFileError> {
    let t = m.file_type();
    let what = if t.is_symlink() {
        match std::fs::read_link(path) {
            Ok(to) => format!("a symbolic link to {}", to.display()),
            Err(_) => "a symbolic link".to_string(),
        }
    } else if t.is_dir() {
        "a folder".to_string()
    } else if !t.is_file() {
        "not a regular file (a FIFO, socket or device)".to_string()
    } else if links(m) > 1 {
        format!(
            "a regular file with {} hard links (another name of the same file)",
            links(m)
        )
    } else {
        return Ok(());
    };
    Err(LockFileError::NotPlain(what))
}

#[cfg(unix)]
fn links(m: &Metadata) -> u64 {
    std::os::unix::fs::MetadataExt::nlink(m)
}

#[cfg(not(unix))]
fn links(_: &Metadata) -> u64 {
    1
}

#[cfg(unix)]
fn same_file(a: &Metadata, b: &Metadata) -> bool {
    use std::os::unix::fs::MetadataExt as _;
    (a.dev(), a.ino()) == (b.dev(), b.ino())
}

#[cfg(not(unix))]
fn same_file(_: &Metadata, _: &Metadata) -> bool {
    true
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_lock_is_created_then_opened_without_truncating() {
        let dir = tempfile::tempdir().unwrap();
        let lock = dir.path().join(".t.parquet.lock");
        drop(open_lock(&lock).unwrap());
        assert!(std::fs::symlink_metadata(&lock).unwrap().is_file());
        std::fs::write(&lock, "123\n").unwrap();
        drop(open_lock(&lock).unwrap());
        assert_eq!(std::fs::read_to_string(&lock).unwrap(), "123\n");
    }

    #[cfg(unix)]
    #[test]
    fn a_symlink_a_folder_or_a_second_link_is_no_lock() {
        let dir = tempfile::tempdir().unwrap();
        let victim = dir.path().join("victim");
        std::fs::write(&victim, "keep").unwrap();
        let lock = dir.path().join(".a.lock");
        std::os::unix::fs::symlink(&victim, &lock).unwrap();
        let Err(LockFileError::NotPlain(what)) = open_lock(&lock) else {
            panic!("a symlink opened as a lock")
        };
        assert!(what.contains("symbolic link"), "{what}");
        // Dangling: O_CREAT would make its target.
        let dangling = dir.path().join(".b.lock");
        std::os::unix::fs::symlink(dir.path().join("made"), &dangling).unwrap();
        assert!(matches!(
            open_lock(&dangling),
            Err(LockFileError::NotPlain(_))
        ));
        assert!(!dir.path().join("made").exists());
        let linked = dir.path().join(".c.lock");
        std::fs::hard_link(&victim, &linked).unwrap();
        assert!(matches!(
            open_lock(&linked),
            Err(LockFileError::NotPlain(_))
        ));
        let folder = dir.path().join(".d.lock");
        std::fs::create_dir(&folder).unwrap();
        assert!(matches!(
            open_lock(&folder),
            Err(LockFileError::NotPlain(_))
        ));
        assert_eq!(std::fs::read_to_string(&victim).unwrap(), "keep");
    }

    #[cfg(unix)]
    #[test]
    fn a_temporary_replaces_a_planted_symlink_not_its_target() {
        let dir = tempfile::tempdir().unwrap();
        let victim = dir.path().join("victim");
        std::fs::write(&victim, "keep").unwrap();
        let tmp = dir.path().join(".t.parquet.tmp-1");
        std::os::unix::fs::symlink(&victim, &tmp).unwrap();
        use std::io::Write as _;
        create_temporary(&tmp).unwrap().write_all(b"new").unwrap();
        assert_eq!(std::fs::read_to_string(&victim).unwrap(), "keep");
        assert!(!std::fs::symlink_metadata(&tmp).unwrap().is_symlink());
        assert_eq!(std::fs::read_to_string(&tmp).unwrap(), "new");
    }
}
