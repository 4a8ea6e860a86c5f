//! A small SVG plotter: axes with ticks and labels, a title, a legend, and a
//! few kinds of marks (lines, bands, scatter, markers, reference lines, text).
//! Enough for the plan, bifurcation and Lyapunov plots and the paper's
//! figures, readable and self-contained; [`stack`] puts panels one above the
//! other in one document.
//!
//! Scatter marks are binned to the pixel grid before drawing, so a plot of a
//! million points costs at most one square per pixel.

mod axes;
mod frame;
#[cfg(test)]
pub(crate) mod inspect;
mod legend;
mod marks;
mod occupancy;
mod path;

use std::fmt::Write as _;

pub use axes::Axis;
pub use legend::LegendPlacement;
pub use marks::{Anchor, Stroke};

use frame::LEFT;
use legend::Swatch;
use marks::Mark;

/// Colours used across plots (colour-blind-safe, Okabe–Ito).
pub mod palette {
    /// Blue.
    pub const BLUE: &str = "#0072B2";
    /// Orange.
    pub const ORANGE: &str = "#E69F00";
    /// Vermillion.
    pub const RED: &str = "#D55E00";
    /// Bluish green.
    pub const GREEN: &str = "#009E73";
    /// Sky blue.
    pub const SKY: &str = "#56B4E9";
    /// Near-black.
    pub const INK: &str = "#222222";
    /// Grey for grid lines.
    pub const GRID: &str = "#DDDDDD";
}

/// A plot in the making.
#[derive(Debug, Clone)]
pub struct Plot {
    title: String,
    x: Axis,
    y: Axis,
    equal_aspect: bool,
    width: f64,
    height: f64,
    marks: Vec<Mark>,
    legend: Vec<(Swatch, String)>,
    placement: LegendPlacement,
    notes: Vec<String>,
}

impl Plot {
    /// An empty plot of 800 × 600 pixels.
    pub fn new(title: impl Into<String>, x: Axis, y: Axis) -> Self {
        Self {
            title: title.into(),
            x,
            y,
            equal_aspect: false,
            width: 800.0,
            height: 600.0,
            marks: Vec::new(),
            legend: Vec::new(),
            placement: LegendPlacement::Corner,
            notes: Vec::new(),
        }
    }

    /// Scales both axes alike (a map), widening one range to fill the frame.
    pub fn equal_aspect(mut self) -> Self {
        self.equal_aspect = true;
        self
    }

    /// Sets the size in pixels (800 × 600 by default); at least 200 × 160.
    pub fn size(mut self, width: f64, height: f64) -> Self {
        self.width = width.max(200.0);
        self.height = height.max(160.0);
        self
    }

    /// A line of text under the title.
    pub fn note(&mut self, text: impl Into<String>) {
        self.notes.push(text.into());
    }

    /// Where the legend goes ([`LegendPlacement::Corner`] by default).
    pub fn legend_placement(mut self, placement: LegendPlacement) -> Self {
        self.placement = placement;
        self
    }

    /// The SVG document.
    pub fn render(&self) -> String {
        self.render_at(None)
    }

    /// The document, or with `panel = Some((i, y))` a nested `<svg>` placed
    /// `y` pixels down whose clip path is named after `i`.
    fn render_at(&self, panel: Option<(usize, f64)>) -> String {
        let (frame, legend) = self.layout();
        let mut s = String::with_capacity(64 * 1024);
        let clip = match panel {
            None => {
                let _ = write!(
                    s,
                    r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" viewBox="0 0 {w} {h}" font-family="Helvetica, Arial, sans-serif" font-size="12">"#,
                    w = self.width,
                    h = self.height
                );
                "plot-area".to_owned()
            }
            Some((i, offset)) => {
                let _ = write!(
                    s,
                    r#"<svg x="0" y="{offset}" width="{w}" height="{h}" viewBox="0 0 {w} {h}">"#,
                    w = self.width,
                    h = self.height
                );
                format!("plot-area-{i}")
            }
        };
        let _ = write!(s, r#"<title>{}</title>"#, escape(&self.title));
        let (top, pw, ph) = (frame.top, frame.width, frame.height);
        let _ = write!(
            s,
            r#"<rect width="100%" height="100%" fill="white"/><defs><clipPath id="{clip}"><rect x="{LEFT}" y="{top}" width="{pw}" height="{ph}"/></clipPath></defs>"#
        );
        self.axes(&mut s, &frame);
        self.marks(&mut s, &frame, &clip);
        if let Some(rect) = legend {
            self.legend(&mut s, rect);
        }
        s.push_str(if panel.is_none() {
            "</svg>\n"
        } else {
            "</svg>"
        });
        s
    }
}

/// Panels one above the other in one document, as wide as the widest;
/// `title` names the whole (each panel keeps its own title).
pub fn stack(title: &str, panels: &[Plot]) -> String {
    let width = panels.iter().map(|p| p.width).fold(0.0, f64::max);
    let height: f64 = panels.iter().map(|p| p.height).sum();
    let mut s = String::with_capacity(64 * 1024);
    let _ = write!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}" viewBox="0 0 {width} {height}" font-family="Helvetica, Arial, sans-serif" font-size="12"><title>{}</title><rect width="100%" height="100%" fill="white"/>"#,
        escape(title)
    );
    let mut offset = 0.0;
    for (i, panel) in panels.iter().enumerate() {
        s.push_str(&panel.render_at(Some((i, offset))));
        offset += panel.height;
    }
    s.push_str("</svg>\n");
    s
}

/// Escapes text for XML.
pub fn escape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            c => out.push(c),
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn plot_has_title_legend_and_escaped_text() {
        let mut plot = Plot::new(
            "a <plot> & more",
            Axis::fit("x (m)", [0.0, 1.0]),
            Axis::fit("y (m)", [0.0, 1.0]),
        )
        .equal_aspect();
        plot.line(
            vec![[0.0, 0.0], [1.0, 1.0]],
            false,
            Stroke::solid(palette::BLUE, 1.0),
            Some("line"),
        );
        plot.scatter(vec![[0.5, 0.5]; 1000], palette::RED, 2.0, Some("dots"));
        let svg = plot.render();
        assert!(svg.starts_with("<svg xmlns=\"http://www.w3.org/2000/svg\""));
        assert!(svg.contains("a &lt;plot&gt; &amp; more"));
        assert!(svg.contains(">line</text>") && svg.contains(">dots</text>"));
        // A thousand identical points are one square.
        assert_eq!(svg.matches("h2v2h-2z").count(), 1);
        assert!(svg.trim_end().ends_with("</svg>"));
    }

    #[test]
    fn stacked_panels_share_one_document_with_distinct_clip_paths() {
        let panel = |title: &str| {
            let mut p = Plot::new(
                title,
                Axis::fit("x", [0.0, 1.0]),
                Axis::fit("y", [0.0, 1.0]),
            )
            .size(600.0, 300.0);
            p.line(
                vec![[0.0, 0.0], [1.0, 1.0]],
                false,
                Stroke::solid(palette::BLUE, 1.0),
                None,
            );
            p
        };
        let svg = stack("both & more", &[panel("top"), panel("bottom")]);
        assert!(
            svg.starts_with(r#"<svg xmlns="http://www.w3.org/2000/svg" width="600" height="600""#)
        );
        assert!(svg.contains("<title>both &amp; more</title>"));
        assert!(svg.contains(r#"<svg x="0" y="0" width="600" height="300""#));
        assert!(svg.contains(r#"<svg x="0" y="300" width="600" height="300""#));
        assert!(svg.contains(r#"id="plot-area-0""#) && svg.contains(r#"url(#plot-area-1)"#));
        assert!(!svg.contains(r#"id="plot-area""#));
        assert_eq!(svg.matches("<svg").count(), 3);
        assert_eq!(svg.matches("</svg>").count(), 3);
        assert!(svg.ends_with("</svg>\n"));
        // A single plot still renders as before.
        assert!(
            panel("alone")
                .render()
                .contains(r#"<clipPath id="plot-area">"#)
        );
    }
}
