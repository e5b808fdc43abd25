//! Output files of every subcommand, checked before any work: never over an
//! input (compared as files: canonical paths through symlinks, and device and
//! inode), never two outputs onto one file, figures only as `.svg`. And the
//! one rule for outputs that cannot be written: a path that cannot be used
//! (missing folder, no permission, a directory, read-only) is an input error,
//! exit 2; a failure while writing (disk full, I/O error) is exit 1.

use super::{CliError, EXIT_FAILURE, EXIT_INPUT};
use platoon_sim::export::WriteError;
use std::io;
use std::path::{Path, PathBuf};

/// A file a command writes: the flag that names it, and whether it is a figure.
#[derive(Clone, Copy, Debug)]
pub struct Output<'a> {
    pub flag: &'static str,
    pub path: &'a Path,
    pub svg: bool,
}

/// The outputs given, from optional flags.
fn given<'a>(flags: &[(&'static str, &'a Option<PathBuf>, bool)]) -> Vec<Output<'a>> {
    flags
        .iter()
        .filter_map(|(flag, p, svg)| {
            p.as_deref().map(|path| Output {
                flag,
                path,
                svg: *svg,
            })
        })
        .collect()
}

/// Where a path leads: the canonical path of the file, or of its folder joined
/// with its name when the file does not exist yet.
fn resolved(p: &Path) -> Option<PathBuf> {
    if let Ok(c) = std::fs::canonicalize(p) {
        return Some(c);
    }
    let name = p.file_name()?;
    let dir = match p.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    std::fs::canonicalize(dir).ok().map(|d| d.join(name))
}

/// Whether two paths name one file (also through symlinks and hard links).
pub fn same_file(a: &Path, b: &Path) -> bool {
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        if let (Ok(x), Ok(y)) = (std::fs::metadata(a), std::fs::metadata(b)) {
            if x.dev() == y.dev() && x.ino() == y.ino() {
                return true;
            }
        }
    }
    match (resolved(a), resolved(b)) {
        (Some(x), Some(y)) => x == y,
        _ => a == b,
    }
}

/// Refuses outputs onto inputs, two outputs onto one file, and figures that are not `.svg`.
pub fn check(inputs: &[(&str, &Path)], outputs: &[Output]) -> Result<(), CliError> {
    for o in outputs {
        check_svg(o)?;
        if let Some((what, p)) = inputs.iter().find(|(_, p)| same_file(o.path, p)) {
            return Err(CliError::input(
                format!(
                    "{} {}: that is the {what} {} (writing it would destroy the input)",
                    o.flag,
                    o.path.display(),
                    p.display()
                ),
                Some(format!("give {} another file", o.flag)),
            ));
        }
    }
    for (i, b) in outputs.iter().enumerate() {
        if let Some(a) = outputs[..i].iter().find(|a| same_file(a.path, b.path)) {
            return Err(CliError::input(
                format!("{} and {} both write {}", a.flag, b.flag, b.path.display()),
                Some("give each output its own file".to_string()),
            ));
        }
    }
    Ok(())
}

/// [`check`] from optional inputs `(what, path)` and optional output flags
/// `(flag, path, is a figure)`.
pub fn check_inputs(
    inputs: &[(&str, Option<&Path>)],
    flags: &[(&'static str, &Option<PathBuf>, bool)],
) -> Result<(), CliError> {
    let inputs: Vec<(&str, &Path)> = inputs
        .iter()
        .filter_map(|(what, p)| p.map(|p| (*what, p)))
        .collect();
    check(&inputs, &given(flags))
}

/// Figures are SVG: a `.png` would hold SVG text under a PNG name.
fn check_svg(o: &Output) -> Result<(), CliError> {
    if !o.svg {
        return Ok(());
    }
    let ext = o.path.extension().and_then(|e| e.to_str());
    if ext.is_some_and(|e| e.eq_ignore_ascii_case("svg")) {
        return Ok(());
    }
    let stem = o
        .path
        .file_stem()
        .map_or("figure".into(), |s| s.to_string_lossy());
    Err(CliError::input(
        format!(
            "{} {}: figures are written as SVG only, and this name does not end in .svg",
            o.flag,
            o.path.display()
        ),
        Some(format!(
            "name it {stem}.svg (convert it afterwards, e.g. `rsvg-convert {stem}.svg -o {stem}.png`)"
        )),
    ))
}

/// `FILE.partial`, where the FMI writers put a file before renaming it to FILE.
pub fn partial(path: &Path) -> PathBuf {
    PathBuf::from(format!("{}.partial", path.display()))
}

/// Whether an I/O error means the path itself cannot be used (exit 2), not a failed write.
pub fn bad_path(e: &io::Error) -> bool {
    use io::ErrorKind::*;
    matches!(
        e.kind(),
        NotFound
            | PermissionDenied
            | IsADirectory
            | NotADirectory
            | ReadOnlyFilesystem
            | InvalidInput
    )
}

/// A failed output, with the exit code of the rule above.
pub fn write_failed(e: WriteError) -> CliError {
    let (code, help) = if bad_path(&e.source) {
        (
            EXIT_INPUT,
            Some("check the path: its folder must exist and be writable".to_string()),
        )
    } else {
        (EXIT_FAILURE, None)
    };
    CliError {
        code,
        message: e.to_string(),
        help,
    }
}

/// Maps a write result to the rule above.
pub fn written(r: Result<(), WriteError>) -> Result<(), CliError> {
    r.map_err(write_failed)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn same_file_sees_through_links_and_dots() {
        let dir = tempfile::tempdir().unwrap();
        let a = dir.path().join("a.toml");
        std::fs::write(&a, "x").unwrap();
        assert!(same_file(&a, &dir.path().join("./a.toml")));
        assert!(!same_file(&a, &dir.path().join("b.toml")));
        #[cfg(unix)]
        {
            let link = dir.path().join("l.toml");
            std::os::unix::fs::symlink(&a, &link).unwrap();
            assert!(same_file(&link, &a));
        }
        // A file that does not exist yet, through a folder with `..`.
        let sub = dir.path().join("sub");
        std::fs::create_dir(&sub).unwrap();
        assert!(same_file(
            &sub.join("../new.csv"),
            &dir.path().join("new.csv")
        ));
    }

    fn out<'a>(flag: &'static str, path: &'a str, svg: bool) -> Output<'a> {
        Output {
            flag,
            path: Path::new(path),
            svg,
        }
    }

    #[test]
    fn figures_must_be_svg() {
        let e = check(&[], &[out("--plot", "map.png", true)]).unwrap_err();
        assert_eq!(e.code, EXIT_INPUT);
        assert!(e.help.unwrap().contains("map.svg"));
        assert!(check(&[], &[out("--plot", "m.SVG", true)]).is_ok());
        assert!(check(&[], &[out("--csv", "map.png", false)]).is_ok());
    }
}
