//! Files and directories a command writes (`--out`, `--plots`, `--csv`).
//!
//! A path that cannot be written is a bad option, so every failure here is an [`InputError`]
//! (exit 2) naming the option, the path and the operating system's reason, in every command.
//! Files are written to a temporary name beside the target and renamed into place, so that a run
//! stopped at any moment (Ctrl-C, SIGTERM) leaves either the complete file or none.

use crate::error::InputError;
use std::path::Path;

/// Create `dir` (and its parents) for the option `opt`, and check that a file can be written in
/// it (a read-only directory fails here, before any computation, not at the end of a long run).
pub fn create_dir(opt: &str, dir: &Path) -> Result<(), InputError> {
    let shown = dir.display();
    if dir.exists() && !dir.is_dir() {
        return Err(InputError::new(
            opt,
            format!("{shown} exists and is not a directory (give a directory to write into)"),
        ));
    }
    std::fs::create_dir_all(dir)
        .map_err(|e| InputError::new(opt, format!("cannot create the directory {shown}: {e}")))?;
    let probe = dir.join(format!(".teleop-write-check-{}", std::process::id()));
    std::fs::write(&probe, b"").map_err(|e| {
        InputError::new(opt, format!("cannot write into the directory {shown}: {e}"))
    })?;
    let _ = std::fs::remove_file(&probe);
    Ok(())
}

/// Write `contents` to `path` for the option `opt`, atomically (a temporary file beside it, then
/// a rename). A path whose parent directory does not exist is an error (nothing is created).
pub fn write_file(opt: &str, path: &Path, contents: &[u8]) -> Result<(), InputError> {
    let shown = path.display();
    if path.is_dir() {
        return Err(InputError::new(
            opt,
            format!("{shown} is a directory (give a file name to write)"),
        ));
    }
    let Some(name) = path.file_name() else {
        return Err(InputError::new(opt, format!("{shown} is not a file name")));
    };
    let mut tmp_name = std::ffi::OsString::from(".");
    tmp_name.push(name);
    tmp_name.push(format!(".tmp-{}", std::process::id()));
    let tmp = path.with_file_name(tmp_name);
    let fail = |e: std::io::Error| InputError::new(opt, format!("cannot write {shown}: {e}"));
    std::fs::write(&tmp, contents).map_err(fail)?;
    std::fs::rename(&tmp, path).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        fail(e)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> std::path::PathBuf {
        let d = std::env::temp_dir().join(format!("teleop-outdir-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn hardening_class8_a_file_where_a_directory_is_expected_is_a_bad_option() {
        let d = scratch("file");
        let f = d.join("plain");
        std::fs::write(&f, b"x").unwrap();
        let e = create_dir("--plots", &f).unwrap_err();
        assert_eq!(e.source, "--plots");
        assert!(e.message.contains("not a directory"), "{e}");
        assert!(e.message.contains(&f.display().to_string()), "{e}");
        let e = create_dir("--plots", &f.join("sub")).unwrap_err();
        assert!(e.message.contains("cannot create the directory"), "{e}");
        let _ = std::fs::remove_dir_all(&d);
    }

    #[test]
    fn hardening_class8_written_files_are_complete_and_leave_no_temporary() {
        let d = scratch("atomic");
        let p = d.join("out.csv");
        write_file("--csv", &p, b"a,b\n1,2\n").unwrap();
        write_file("--csv", &p, b"a,b\n3,4\n").unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"a,b\n3,4\n");
        let names: Vec<_> = std::fs::read_dir(&d)
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names.len(), 1, "{names:?}");
        let e = write_file("--csv", &d, b"").unwrap_err();
        assert!(e.message.contains("is a directory"), "{e}");
        let e = write_file("--csv", &d.join("missing").join("x.csv"), b"").unwrap_err();
        assert!(e.message.starts_with("cannot write"), "{e}");
        assert!(e.message.contains("No such file"), "{e}");
        let _ = std::fs::remove_dir_all(&d);
    }
}
