//! Writing `<base>.png` and `<base>.svg` atomically: each is drawn into a
//! temporary file in the same directory and renamed over the target, so a
//! reader (or an interrupted run) never sees a half-written figure.

use std::ffi::OsString;
use std::fs;
use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::{BitMapBackend, DrawingArea, DrawingBackend, IntoDrawingArea, SVGBackend};

use crate::{font, FigureFiles, PlotError, MAX_SIDE_PX, MIN_SIZE_PX};

/// Which kind of backend is drawn on; thick lines are drawn differently.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Target {
    /// The PNG bitmap.
    Raster,
    /// The SVG document.
    Vector,
}

/// A figure that can be drawn on any plotters backend (PNG and SVG get the
/// same drawing code).
pub(crate) trait Figure {
    /// Draw everything onto `root` (already the full image).
    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        target: Target,
    ) -> Result<(), PlotError>;
}

/// Turn any plotters error into ours, keeping its message.
pub(crate) fn draw_err<E: std::fmt::Display>(e: E) -> PlotError {
    PlotError::Draw {
        message: e.to_string(),
    }
}

/// The PNG encoder's error in plain words with the file it was writing
/// (issue 11: a full disk surfaced as `Drawing backend error:
/// ImageError(IoError(…))`). An I/O cause becomes [`PlotError::Io`] on the
/// target path; anything else stays a drawing error.
fn present_err<E: std::error::Error + 'static>(target: &Path, e: &E) -> PlotError {
    let mut cause: Option<&(dyn std::error::Error + 'static)> = Some(e);
    while let Some(c) = cause {
        if let Some(io) = c.downcast_ref::<std::io::Error>() {
            return io_err(target)(std::io::Error::new(io.kind(), io.to_string()));
        }
        cause = c.source();
    }
    // plotters wraps the encoder's io::Error without exposing it as a
    // source; its Debug text still carries the operating system's words.
    let text = format!("{e:?}");
    if let Some(rest) = text.split("message: \"").nth(1) {
        if let Some(msg) = rest.split('"').next() {
            return io_err(target)(std::io::Error::other(msg.to_string()));
        }
    }
    draw_err(e)
}

/// Reject sizes outside the supported range before allocating a buffer.
pub(crate) fn validate_size(size_px: (u32, u32)) -> Result<(), PlotError> {
    let (w, h) = size_px;
    if w < MIN_SIZE_PX.0 || h < MIN_SIZE_PX.1 || w > MAX_SIDE_PX || h > MAX_SIDE_PX {
        return Err(PlotError::InvalidSize {
            width_px: w,
            height_px: h,
        });
    }
    Ok(())
}

/// `<base>.<ext>`: the extension is appended, so a base like `fig.11` keeps
/// its dot.
fn with_ext(base: &Path, ext: &str) -> Result<PathBuf, PlotError> {
    if base.file_name().is_none() {
        return Err(PlotError::InvalidBase {
            base: base.to_path_buf(),
        });
    }
    let mut s: OsString = base.as_os_str().to_owned();
    s.push(".");
    s.push(ext);
    Ok(PathBuf::from(s))
}

fn io_err(path: &Path) -> impl FnOnce(std::io::Error) -> PlotError + '_ {
    move |source| PlotError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// Rename `tmp` over `target`, removing `tmp` if that fails.
fn commit(tmp: &Path, target: &Path) -> Result<(), PlotError> {
    vdbench_atomicfile::rename_into_place(tmp, target).map_err(io_err(target))
}

/// A fresh temp name beside `target` ending in `.tmp.<ext>` (the PNG
/// encoder picks its format from the extension).
fn temp_beside(target: &Path, ext: &str) -> Result<PathBuf, PlotError> {
    vdbench_atomicfile::temp_path_with_extension(target, ext).map_err(io_err(target))
}

/// Draw `fig` at `size_px` into `<base>.png` and `<base>.svg`.
pub(crate) fn write_figure<F: Figure>(
    base: &Path,
    size_px: (u32, u32),
    fig: &F,
) -> Result<FigureFiles, PlotError> {
    validate_size(size_px)?;
    font::ensure_registered()?;
    let png = with_ext(base, "png")?;
    let svg = with_ext(base, "svg")?;
    if let Some(dir) = png.parent().filter(|d| !d.as_os_str().is_empty()) {
        fs::create_dir_all(dir).map_err(io_err(dir))?;
    }

    let tmp = temp_beside(&png, "png")?;
    let drawn = (|| {
        let root = BitMapBackend::new(&tmp, size_px).into_drawing_area();
        fig.draw(&root, Target::Raster)?;
        root.present().map_err(|e| present_err(&png, &e))
        // `root` drops here, before the clean-up below.
    })();
    if let Err(e) = drawn {
        let _ = fs::remove_file(&tmp);
        return Err(e);
    }
    commit(&tmp, &png)?;

    let mut text = String::new();
    {
        let root = SVGBackend::with_string(&mut text, size_px).into_drawing_area();
        fig.draw(&root, Target::Vector)?;
        root.present().map_err(draw_err)?;
    }
    let tmp = temp_beside(&svg, "svg")?;
    fs::write(&tmp, text.as_bytes()).map_err(|e| {
        let _ = fs::remove_file(&tmp);
        io_err(&svg)(e)
    })?;
    commit(&tmp, &svg)?;
    Ok(FigureFiles { png, svg })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An encoder error wrapping an io::Error, as plotters' bitmap backend does.
    #[derive(Debug)]
    struct Wrapped(std::io::Error);
    impl std::fmt::Display for Wrapped {
        fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
            write!(f, "ImageError(IoError({:?}))", self.0)
        }
    }
    impl std::error::Error for Wrapped {
        fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
            Some(&self.0)
        }
    }
    /// The same without a source: only the Debug text carries the words.
    #[derive(Debug)]
    struct Opaque {
        #[allow(dead_code)] // read through Debug
        inner: std::io::Error,
    }
    impl std::fmt::Display for Opaque {
        fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
            write!(f, "Drawing backend error: {self:?}")
        }
    }
    impl std::error::Error for Opaque {}

    #[test]
    fn encoder_io_errors_name_the_file_in_plain_words() {
        let full = || std::io::Error::from_raw_os_error(28); // ENOSPC
        let target = Path::new("out/fig.png");
        let e = present_err(target, &Wrapped(full()));
        let text = e.to_string();
        assert!(text.starts_with("cannot write out/fig.png: "), "{text}");
        assert!(!text.contains("ImageError"), "{text}");
        let e = present_err(target, &Opaque { inner: full() });
        let text = e.to_string();
        assert!(text.starts_with("cannot write out/fig.png: "), "{text}");
        assert!(!text.contains("Drawing backend"), "{text}");
    }

    #[test]
    fn extension_is_appended_not_replaced() {
        assert_eq!(
            with_ext(Path::new("out/fig.11"), "png").unwrap(),
            PathBuf::from("out/fig.11.png")
        );
        assert!(matches!(
            with_ext(Path::new("/"), "png"),
            Err(PlotError::InvalidBase { .. })
        ));
        assert!(matches!(
            with_ext(Path::new(""), "svg"),
            Err(PlotError::InvalidBase { .. })
        ));
    }

    #[test]
    fn temp_names_are_unique_hidden_and_keep_the_extension() {
        let t = Path::new("/tmp/x/fig.png");
        let (a, b) = (
            temp_beside(t, "png").unwrap(),
            temp_beside(t, "png").unwrap(),
        );
        assert_ne!(a, b);
        assert_eq!(a.parent(), t.parent());
        let name = a.file_name().unwrap().to_string_lossy().into_owned();
        assert!(
            name.starts_with(".fig.png.") && name.ends_with(".tmp.png"),
            "{name}"
        );
    }

    #[test]
    fn sizes_outside_the_range_are_rejected() {
        assert!(validate_size((1500, 1100)).is_ok());
        assert!(matches!(
            validate_size((0, 700)),
            Err(PlotError::InvalidSize {
                width_px: 0,
                height_px: 700
            })
        ));
        assert!(validate_size((MAX_SIDE_PX + 1, 700)).is_err());
        assert!(validate_size((MIN_SIZE_PX.0, MIN_SIZE_PX.1 - 1)).is_err());
    }
}
