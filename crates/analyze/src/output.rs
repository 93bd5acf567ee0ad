//! Where analysis leaves files: every chart as SVG and PNG in the embedded font, every table
//! as CSV or Parquet, each written beside its name and renamed so a reader never sees half.

use std::fs::File;
use std::path::{Path, PathBuf};
use std::sync::Once;

use plotters::coord::Shift;
use plotters::prelude::*;
use polars::prelude::*;

use crate::error::{Error, Result};

static FONT: &[u8] = include_bytes!("../fonts/DejaVuSans.ttf");
/// The family every chart's text is drawn in (the embedded DejaVu Sans: no system fonts).
pub(crate) const FAMILY: &str = "sans-serif";
/// Every chart's size, px.
pub(crate) const SIZE: (u32, u32) = (900, 560);

pub(crate) fn register_embedded_font() -> Result<()> {
    static ONCE: Once = Once::new();
    let mut ok = true;
    ONCE.call_once(|| ok = plotters::style::register_font(FAMILY, FontStyle::Normal, FONT).is_ok());
    if ok {
        Ok(())
    } else {
        Err(Error::Write {
            path: "fonts/DejaVuSans.ttf".into(),
            reason: "the embedded font does not load".into(),
        })
    }
}

/// A drawing's outcome: plotters' errors as text.
pub(crate) type DrawResult = std::result::Result<(), String>;

pub(crate) fn e2s<E: std::fmt::Debug>(e: E) -> String {
    format!("{e:?}")
}

/// Draws one chart into `dir/name.svg` and `dir/name.png` (the same drawing on both
/// backends) and adds them to `out`.
pub(crate) fn both(
    dir: &Path,
    name: &str,
    out: &mut Vec<PathBuf>,
    draw_svg: impl Fn(DrawingArea<SVGBackend<'_>, Shift>) -> DrawResult,
    draw_png: impl Fn(DrawingArea<BitMapBackend<'_>, Shift>) -> DrawResult,
) -> Result<()> {
    register_embedded_font()?;
    let svg = dir.join(format!("{name}.svg"));
    draw_svg(SVGBackend::new(&svg, SIZE).into_drawing_area()).map_err(|reason| Error::Write {
        path: svg.clone(),
        reason,
    })?;
    let png = dir.join(format!("{name}.png"));
    draw_png(BitMapBackend::new(&png, SIZE).into_drawing_area()).map_err(|reason| {
        Error::Write {
            path: png.clone(),
            reason,
        }
    })?;
    out.push(svg);
    out.push(png);
    Ok(())
}

/// A table's file format.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    Csv,
    Parquet,
}

impl Format {
    pub fn extension(self) -> &'static str {
        match self {
            Format::Csv => "csv",
            Format::Parquet => "parquet",
        }
    }
}

/// Writes `df` as `dir/name.EXT`, atomically; returns the path.
pub(crate) fn write_table(
    df: &mut DataFrame,
    dir: &Path,
    name: &str,
    format: Format,
) -> Result<PathBuf> {
    let ext = format.extension();
    let path = dir.join(format!("{name}.{ext}"));
    let tmp = dir.join(format!(".{name}.{ext}.tmp"));
    let err = |reason: String| Error::Write {
        path: path.clone(),
        reason,
    };
    let file = File::create(&tmp).map_err(|e| err(e.to_string()))?;
    match format {
        Format::Csv => CsvWriter::new(file)
            .finish(df)
            .map_err(|e| err(e.to_string()))?,
        Format::Parquet => {
            ParquetWriter::new(file)
                .with_compression(ParquetCompression::Zstd(None))
                .finish(df)
                .map_err(|e| err(e.to_string()))?;
        }
    }
    std::fs::rename(&tmp, &path).map_err(|e| err(e.to_string()))?;
    Ok(path)
}
