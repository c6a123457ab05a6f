//! Labels with overbars (p̄, ḡ): the text drawn in runs, and each letter that carries a
//! combining macron (U+0304) drawn on its own with the bar as a line above it.
//!
//! The bitmap backend places every glyph's ink at the pen position, so a combining mark, which
//! has no advance of its own, lands on the letter after the one it belongs to. Drawing the bar
//! as a line, from the widths of the text before it, puts it over its letter in the PNG and the
//! SVG alike.

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::FontTransform;

/// The combining macron, written after the letter it bars.
const MACRON: char = '\u{0304}';

/// One piece of a label: a run of plain text, or one letter with a bar over it.
#[derive(Debug, PartialEq)]
pub enum Run {
    Plain(String),
    Barred(char),
}

/// The runs of a label, the macrons taken out of the text.
pub fn runs(text: &str) -> Vec<Run> {
    let chars: Vec<char> = text.chars().collect();
    let mut out = Vec::new();
    let mut plain = String::new();
    let mut i = 0;
    while i < chars.len() {
        if chars.get(i + 1) == Some(&MACRON) && chars[i] != MACRON {
            if !plain.is_empty() {
                out.push(Run::Plain(std::mem::take(&mut plain)));
            }
            out.push(Run::Barred(chars[i]));
            i += 2;
        } else {
            // A macron with nothing before it has no letter to bar: it is left out.
            if chars[i] != MACRON {
                plain.push(chars[i]);
            }
            i += 1;
        }
    }
    if !plain.is_empty() {
        out.push(Run::Plain(plain));
    }
    out
}

/// The width of a piece of text in this font, in pixels (the sum of its glyphs' advances,
/// which is how far the backends move between glyphs).
pub fn width(text: &str, size: f64) -> i32 {
    ("sans-serif", size).into_font().box_size(text).map(|(w, _)| w as i32).unwrap_or(0)
}

/// The width of a whole label, bars aside.
pub fn label_width(text: &str, size: f64) -> i32 {
    runs(text)
        .iter()
        .map(|r| match r {
            Run::Plain(s) => width(s, size),
            Run::Barred(c) => width(&c.to_string(), size),
        })
        .sum()
}

/// Where a label sits against its point.
#[derive(Clone, Copy)]
pub enum Align {
    /// The point is the start of the text, at the top of its line.
    Start,
    /// The point is the middle of the text, at the top of its line.
    Centre,
}

/// Which way a label reads.
#[derive(Clone, Copy)]
pub enum Direction {
    /// Left to right.
    Across,
    /// Bottom to top (a y axis' label).
    Up,
}

/// Draws `text` at `at` (pixels of `area`), its bars over their letters.
pub fn draw_label<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    text: &str,
    size: f64,
    at: (i32, i32),
    align: Align,
    direction: Direction,
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let transform = match direction {
        Direction::Across => FontTransform::None,
        Direction::Up => FontTransform::Rotate270,
    };
    // Offsets along the text (u) and down across it (v), turned with the text.
    let place = |u: i32, v: i32| {
        let (dx, dy) = transform.transform(u, v);
        (at.0 + dx, at.1 + dy)
    };
    let font = ("sans-serif", size).into_font().transform(transform.clone());
    let mut u = match align {
        Align::Start => 0,
        Align::Centre => -label_width(text, size) / 2,
    };
    for run in runs(text) {
        let piece = match &run {
            Run::Plain(s) => s.clone(),
            Run::Barred(c) => c.to_string(),
        };
        area.draw(&Text::new(piece.clone(), place(u, 0), font.clone()))
            .map_err(|e| e.to_string())?;
        let w = width(&piece, size);
        if let Run::Barred(_) = run {
            // Over the letter's ink (most of its advance), just above its top.
            let v = -(size * 0.08).round() as i32;
            let (a, b) = (u + (0.12 * w as f64) as i32, u + (0.88 * w as f64).ceil() as i32);
            let stroke = BLACK.stroke_width((size / 14.0).round().max(1.0) as u32);
            area.draw(&PathElement::new(vec![place(a, v), place(b, v)], stroke))
                .map_err(|e| e.to_string())?;
        }
        u += w;
    }
    Ok(())
}
