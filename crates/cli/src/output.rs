//! Where a command writes, so that no input costs the user data.
//!
//! Outputs are checked before anything runs ([`check_outputs`]): none may name an input or
//! another output, and each directory must take a new file. Files are written next to their
//! target and renamed into place ([`write_atomically`], [`StreamedFile`]), so a failed run never
//! leaves a half-written file and never replaces a good one with a broken one. An output that
//! exists and is not a regular file (`/dev/null`, `/dev/stdout`, a named pipe) is written
//! directly: renaming a file onto a device would replace the device.

use std::fs::File;
use std::io::{BufWriter, Write as _};
use std::path::{Path, PathBuf};

/// One output of a command: the flag that names it and the path it names.
pub struct Output<'a> {
    pub flag: &'static str,
    pub path: &'a Path,
    /// The path names a directory the command writes files into (otherwise a file).
    pub directory: bool,
}

impl<'a> Output<'a> {
    pub fn file(flag: &'static str, path: &'a Path) -> Self {
        Output {
            flag,
            path,
            directory: false,
        }
    }

    pub fn directory(flag: &'static str, path: &'a Path) -> Self {
        Output {
            flag,
            path,
            directory: true,
        }
    }
}

/// Refuses, before anything runs, an output that names an input, two outputs that name the same
/// file, a file output that is a directory, and an output whose directory cannot take a new file
/// (missing directories are created).
pub fn check_outputs(outputs: &[Output], inputs: &[&Path]) -> Result<(), String> {
    let inputs: Vec<PathBuf> = inputs.iter().filter_map(|p| identity(p)).collect();
    let mut seen: Vec<(&'static str, PathBuf)> = Vec::new();
    for out in outputs {
        let name = out.path.display();
        if !out.directory && is_special(out.path) {
            std::fs::OpenOptions::new()
                .write(true)
                .open(out.path)
                .map_err(|e| format!("{} {name}: {e}", out.flag))?;
            continue;
        }
        let id = identity(out.path).unwrap_or_else(|| out.path.to_path_buf());
        if inputs.contains(&id) {
            return Err(format!(
                "{} {name}: is an input of this command, not overwritten",
                out.flag
            ));
        }
        if let Some((flag, _)) = seen.iter().find(|(_, other)| *other == id) {
            return Err(format!(
                "{} {name}: {flag} names the same file; give each output its own",
                out.flag
            ));
        }
        seen.push((out.flag, id));
        if out.directory {
            writable_directory(out.path).map_err(|e| format!("{} {name}: {e}", out.flag))?;
        } else {
            if out.path.is_dir() {
                return Err(format!("{} {name}: is a directory, not a file", out.flag));
            }
            writable_directory(parent(out.path))
                .map_err(|e| format!("{} {name}: {e}", out.flag))?;
        }
    }
    Ok(())
}

/// An existing path that is neither a regular file nor a directory (a device, a pipe, a
/// socket), following symbolic links.
fn is_special(path: &Path) -> bool {
    std::fs::metadata(path).is_ok_and(|m| !m.is_file() && !m.is_dir())
}

/// The directory a file is written in (`.` for a bare file name).
fn parent(path: &Path) -> &Path {
    path.parent()
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or(Path::new("."))
}

/// The canonical path of `path`, or of its directory joined with its name when the file does
/// not exist yet; `None` when neither resolves.
fn identity(path: &Path) -> Option<PathBuf> {
    std::fs::canonicalize(path).ok().or_else(|| {
        Some(
            std::fs::canonicalize(parent(path))
                .ok()?
                .join(path.file_name()?),
        )
    })
}

/// Creates `dir` if missing and proves it takes a new file (one created and removed).
fn writable_directory(dir: &Path) -> Result<(), String> {
    std::fs::create_dir_all(dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    let probe = dir.join(format!(".saffron-write-check-{}", std::process::id()));
    File::create(&probe)
        .map_err(|e| format!("cannot write in {}: {e}", dir.display()))
        .map(|_| {
            let _ = std::fs::remove_file(&probe);
        })
}

/// The temporary sibling a file is written to before it is renamed into place.
fn temporary(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().to_string())
        .unwrap_or_default();
    path.with_file_name(format!(".{name}.tmp"))
}

/// Writes a file through a temporary sibling and a rename (creating missing directories).
pub fn write_atomically(
    path: &Path,
    write: impl FnOnce(&Path) -> Result<(), String>,
) -> Result<(), String> {
    if is_special(path) {
        return write(path).map_err(|e| format!("{}: {e}", path.display()));
    }
    std::fs::create_dir_all(parent(path)).map_err(|e| format!("{}: {e}", path.display()))?;
    let tmp = temporary(path);
    let result = write(&tmp).and_then(|()| std::fs::rename(&tmp, path).map_err(|e| e.to_string()));
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result.map_err(|e| format!("{}: {e}", path.display()))
}

/// A file written as it is computed (e.g. a CSV row per step) into its temporary sibling, and
/// renamed into place by [`StreamedFile::finish`]. Dropped unfinished, the temporary file is
/// removed and the target left as it was.
pub struct StreamedFile {
    path: PathBuf,
    /// The temporary sibling; `None` for a device or pipe, written directly.
    tmp: Option<PathBuf>,
    out: Option<BufWriter<File>>,
}

impl StreamedFile {
    pub fn create(path: &Path) -> Result<StreamedFile, String> {
        let error = |e: std::io::Error| format!("{}: {e}", path.display());
        let (file, tmp) = if is_special(path) {
            let file = std::fs::OpenOptions::new().write(true).open(path);
            (file.map_err(error)?, None)
        } else {
            std::fs::create_dir_all(parent(path)).map_err(error)?;
            let tmp = temporary(path);
            (File::create(&tmp).map_err(error)?, Some(tmp))
        };
        Ok(StreamedFile {
            path: path.to_path_buf(),
            tmp,
            out: Some(BufWriter::new(file)),
        })
    }

    /// Writes through `write`; an error names the file.
    pub fn write(
        &mut self,
        write: impl FnOnce(&mut BufWriter<File>) -> std::io::Result<()>,
    ) -> Result<(), String> {
        match self.out.as_mut() {
            Some(out) => write(out).map_err(|e| format!("{}: {e}", self.path.display())),
            None => Ok(()),
        }
    }

    /// Hands what was written so far to the file (rows written rarely, e.g. one per trial, are
    /// then visible as they come).
    pub fn flush(&mut self) -> Result<(), String> {
        self.write(std::io::Write::flush)
    }

    /// Flushes what was written and renames it into place.
    pub fn finish(mut self) -> Result<(), String> {
        let name = self.path.display().to_string();
        let out = self.out.take().ok_or_else(|| format!("{name}: closed"))?;
        let file = out
            .into_inner()
            .map_err(|e| format!("{name}: {}", e.error()))?;
        let Some(tmp) = &self.tmp else {
            return Ok(());
        };
        file.sync_all().map_err(|e| format!("{name}: {e}"))?;
        std::fs::rename(tmp, &self.path).map_err(|e| format!("{name}: {e}"))
    }
}

impl Drop for StreamedFile {
    fn drop(&mut self) {
        if let (Some(_), Some(tmp)) = (self.out.take(), &self.tmp) {
            let _ = std::fs::remove_file(tmp);
        }
    }
}

/// A CSV written row by row as a run computes them (its header first), renamed into place
/// when the run ends.
pub struct CsvStream(Option<StreamedFile>);

impl CsvStream {
    /// Opens the CSV at `path` (if any) and writes its header.
    pub fn new(path: Option<&Path>, header: &str) -> Result<Self, String> {
        let mut file = path.map(StreamedFile::create).transpose()?;
        if let Some(file) = file.as_mut() {
            file.write(|out| writeln!(out, "{header}"))?;
        }
        Ok(CsvStream(file))
    }

    pub fn row(
        &mut self,
        write: impl FnOnce(&mut std::io::BufWriter<std::fs::File>) -> std::io::Result<()>,
    ) -> Result<(), String> {
        self.0.as_mut().map_or(Ok(()), |file| file.write(write))
    }

    /// Hands the rows written so far to the file (for rows that come rarely, e.g. one per
    /// trial).
    pub fn flush(&mut self) -> Result<(), String> {
        self.0.as_mut().map_or(Ok(()), StreamedFile::flush)
    }

    /// Completes the CSV: every row written is whole, and the file is renamed into place.
    pub fn finish(self) -> Result<(), String> {
        self.0.map_or(Ok(()), StreamedFile::finish)
    }
}
