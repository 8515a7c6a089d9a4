//! One figure, drawn once per format: the same drawing code on plotters' SVG and bitmap
//! backends, so `<name>.svg` and `<name>.png` have the same layout.

use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;

use super::font;

/// Something drawn on a canvas of a fixed size.
pub trait Figure {
    /// Width and height in pixels.
    fn size(&self) -> (u32, u32);
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String>;
}

/// A drawing error as text.
pub fn err<E: std::error::Error + Send + Sync>(e: DrawingAreaErrorKind<E>) -> String {
    e.to_string()
}

/// Write `figure` as `<name>.svg` and `<name>.png` into `dir`; returns their paths.
pub fn save(figure: &impl Figure, dir: &Path, name: &str) -> Result<Vec<PathBuf>, String> {
    font::register()?;
    let size = figure.size();
    let svg = dir.join(format!("{name}.svg"));
    let png = dir.join(format!("{name}.png"));
    let in_file = |path: &Path, e: String| format!("{}: {e}", path.display());
    render(SVGBackend::new(&svg, size).into_drawing_area(), figure)
        .map_err(|e| in_file(&svg, e))?;
    render(BitMapBackend::new(&png, size).into_drawing_area(), figure)
        .map_err(|e| in_file(&png, e))?;
    Ok(vec![svg, png])
}

fn render<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    figure: &impl Figure,
) -> Result<(), String> {
    root.fill(&WHITE).map_err(err)?;
    figure.draw(&root)?;
    root.present().map_err(err)
}
