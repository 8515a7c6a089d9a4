//! A legend: a column of samples (a line, a line with a marker, a filled cell) and labels,
//! drawn in its own area beside the axes.

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::canvas::err;
use super::font::FAMILY;

/// Height of one legend row, in pixels.
pub const ROW: u32 = 18;
const FONT_SIZE: u32 = 14;
/// Where the first row is, from the top of the legend's area.
const TOP: i32 = 30;

/// The sample of one entry.
#[derive(Clone, Copy)]
pub enum Key {
    Line {
        color: RGBColor,
        dashed: bool,
    },
    Marker(RGBColor),
    Cell(RGBColor),
    /// A label with no sample (a note under the entries).
    None,
}

pub struct Entry {
    pub key: Key,
    pub label: String,
}

impl Entry {
    pub fn new(key: Key, label: impl Into<String>) -> Self {
        Self { key, label: label.into() }
    }
}

/// The width a legend of `entries` needs, in pixels, between `min` and `max`.
pub fn width(entries: &[Entry], min: u32, max: u32) -> u32 {
    let style = TextStyle::from((FAMILY, FONT_SIZE));
    let text = |s: &str| style.font.box_size(s).map_or(9 * s.chars().count() as u32, |b| b.0);
    let longest = entries.iter().map(|e| text(&e.label)).max().unwrap_or(0);
    (54 + longest).clamp(min, max)
}

/// The height of a legend of `n` entries.
pub fn height(n: usize) -> u32 {
    TOP as u32 + ROW * n as u32
}

pub fn draw<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[Entry],
) -> Result<(), String> {
    let font =
        (FAMILY, FONT_SIZE).into_font().color(&BLACK).pos(Pos::new(HPos::Left, VPos::Center));
    for (k, entry) in entries.iter().enumerate() {
        let y = TOP + ROW as i32 * k as i32;
        let line = |color: RGBColor, from: i32, to: i32| {
            area.draw(&PathElement::new(vec![(from, y), (to, y)], color.stroke_width(2)))
        };
        match entry.key {
            Key::Line { color, dashed: true } => {
                line(color, 8, 18).map_err(err)?;
                line(color, 24, 34).map_err(err)?;
            }
            Key::Line { color, dashed: false } => line(color, 8, 34).map_err(err)?,
            Key::Marker(color) => {
                line(color, 8, 34).map_err(err)?;
                area.draw(&Circle::new((21, y), 4, color.filled())).map_err(err)?;
            }
            Key::Cell(color) => {
                area.draw(&Rectangle::new([(10, y - 6), (32, y + 6)], color.filled()))
                    .map_err(err)?;
                area.draw(&Rectangle::new([(10, y - 6), (32, y + 6)], BLACK.mix(0.4)))
                    .map_err(err)?;
            }
            Key::None => {}
        }
        area.draw(&Text::new(entry.label.clone(), (42, y), font.clone())).map_err(err)?;
    }
    Ok(())
}
