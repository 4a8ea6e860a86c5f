//! Marks: what a plot draws in its frame (lines, bands, scatter, markers,
//! reference lines, text), the [`Plot`] methods that add them, and their
//! drawing, clipped to the frame except for text.

use std::collections::BTreeSet;
use std::fmt::Write as _;

use super::frame::{Frame, LEFT};
use super::legend::Swatch;
use super::path::path;
use super::{Plot, escape};

/// How a line is drawn.
#[derive(Debug, Clone, Copy)]
pub struct Stroke {
    /// Colour.
    pub color: &'static str,
    /// Width, pixels.
    pub width: f64,
    /// Opacity, 0 to 1.
    pub opacity: f64,
    /// Dashed.
    pub dashed: bool,
}

impl Stroke {
    /// A solid line.
    pub const fn solid(color: &'static str, width: f64) -> Self {
        Self {
            color,
            width,
            opacity: 1.0,
            dashed: false,
        }
    }
}

#[derive(Debug, Clone)]
pub(super) enum Mark {
    Line {
        points: Vec<[f64; 2]>,
        closed: bool,
        stroke: Stroke,
    },
    /// A line whose width is in data units (a band around a curve).
    Band {
        points: Vec<[f64; 2]>,
        closed: bool,
        width: f64,
        color: &'static str,
        opacity: f64,
    },
    Scatter {
        points: Vec<[f64; 2]>,
        color: &'static str,
        size: f64,
        /// Draw vertically adjacent cells as one rectangle.
        runs: bool,
    },
    /// Circles of a fixed pixel radius, one per point (not binned).
    Markers {
        points: Vec<[f64; 2]>,
        color: &'static str,
        radius: f64,
        hollow: bool,
    },
    HLine {
        y: f64,
        stroke: Stroke,
    },
    VLine {
        x: f64,
        stroke: Stroke,
    },
    /// Text at a data point, shifted by `offset` pixels.
    Text {
        at: [f64; 2],
        text: String,
        offset: [f64; 2],
        anchor: Anchor,
    },
}

/// Where a text mark sits relative to its point.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Anchor {
    /// The text starts at the point.
    Start,
    /// The text is centred on the point.
    Middle,
    /// The text ends at the point.
    End,
}

impl Anchor {
    const fn name(self) -> &'static str {
        match self {
            Self::Start => "start",
            Self::Middle => "middle",
            Self::End => "end",
        }
    }
}

impl Mark {
    /// The data points of a mark, if it has any.
    pub(super) fn points(&self) -> Option<&[[f64; 2]]> {
        match self {
            Self::Line { points, .. }
            | Self::Band { points, .. }
            | Self::Scatter { points, .. }
            | Self::Markers { points, .. } => Some(points),
            Self::Text { at, .. } => Some(std::slice::from_ref(at)),
            Self::HLine { .. } | Self::VLine { .. } => None,
        }
    }
}

impl Plot {
    /// A polyline (closed: back to its first point).
    pub fn line(
        &mut self,
        points: Vec<[f64; 2]>,
        closed: bool,
        stroke: Stroke,
        legend: Option<&str>,
    ) {
        if let Some(label) = legend {
            self.legend.push((Swatch::Line(stroke), label.to_owned()));
        }
        self.marks.push(Mark::Line {
            points,
            closed,
            stroke,
        });
    }

    /// A band of `width` data units around a polyline.
    pub fn band(
        &mut self,
        points: Vec<[f64; 2]>,
        closed: bool,
        width: f64,
        color: &'static str,
        legend: Option<&str>,
    ) {
        let opacity = 0.22;
        if let Some(label) = legend {
            self.legend
                .push((Swatch::Band(color, opacity), label.to_owned()));
        }
        self.marks.push(Mark::Band {
            points,
            closed,
            width,
            color,
            opacity,
        });
    }

    /// Points as small squares of `size` pixels, binned to the pixel grid.
    pub fn scatter(
        &mut self,
        points: Vec<[f64; 2]>,
        color: &'static str,
        size: f64,
        legend: Option<&str>,
    ) {
        if let Some(label) = legend {
            self.legend.push((Swatch::Dot(color), label.to_owned()));
        }
        self.marks.push(Mark::Scatter {
            points,
            color,
            size,
            runs: false,
        });
    }

    /// Like [`Plot::scatter`], for dense clouds (bifurcation diagrams,
    /// attractors): cells that touch vertically are drawn as one rectangle,
    /// which keeps the document small where the cloud is solid.
    pub fn scatter_dense(
        &mut self,
        points: Vec<[f64; 2]>,
        color: &'static str,
        size: f64,
        legend: Option<&str>,
    ) {
        if let Some(label) = legend {
            self.legend.push((Swatch::Dot(color), label.to_owned()));
        }
        self.marks.push(Mark::Scatter {
            points,
            color,
            size,
            runs: true,
        });
    }

    /// A circle of `radius` pixels at each point, filled or hollow: for a
    /// few points that must stand out (waypoints, marked values).
    pub fn markers(
        &mut self,
        points: Vec<[f64; 2]>,
        color: &'static str,
        radius: f64,
        hollow: bool,
        legend: Option<&str>,
    ) {
        if let Some(label) = legend {
            self.legend
                .push((Swatch::Marker(color, radius, hollow), label.to_owned()));
        }
        self.marks.push(Mark::Markers {
            points,
            color,
            radius,
            hollow,
        });
    }

    /// A vertical reference line across the plot.
    pub fn vline(&mut self, x: f64, stroke: Stroke, legend: Option<&str>) {
        if let Some(label) = legend {
            self.legend.push((Swatch::Line(stroke), label.to_owned()));
        }
        self.marks.push(Mark::VLine { x, stroke });
    }

    /// A label at data point `at`, shifted by `offset` pixels (x right, y
    /// down).
    pub fn text(
        &mut self,
        at: [f64; 2],
        text: impl Into<String>,
        offset: [f64; 2],
        anchor: Anchor,
    ) {
        self.marks.push(Mark::Text {
            at,
            text: text.into(),
            offset,
            anchor,
        });
    }

    /// A horizontal reference line across the plot.
    pub fn hline(&mut self, y: f64, stroke: Stroke, legend: Option<&str>) {
        if let Some(label) = legend {
            self.legend.push((Swatch::Line(stroke), label.to_owned()));
        }
        self.marks.push(Mark::HLine { y, stroke });
    }

    /// The marks, clipped to the frame, then the text marks unclipped.
    pub(super) fn marks(&self, s: &mut String, f: &Frame, clip: &str) {
        let (top, pw, ph) = (f.top, f.width, f.height);
        let px = |v: f64| f.px(v);
        let py = |v: f64| f.py(v);
        let _ = write!(s, r#"<g clip-path="url(#{clip})">"#);
        for mark in &self.marks {
            match mark {
                Mark::Line {
                    points,
                    closed,
                    stroke,
                } => {
                    let d = path(points, *closed, &px, &py);
                    let _ = write!(
                        s,
                        r#"<path d="{d}" fill="none" stroke="{}" stroke-width="{}" stroke-opacity="{}" stroke-linejoin="round"{}/>"#,
                        stroke.color,
                        stroke.width,
                        stroke.opacity,
                        if stroke.dashed {
                            r#" stroke-dasharray="6 4""#
                        } else {
                            ""
                        }
                    );
                }
                Mark::Band {
                    points,
                    closed,
                    width,
                    color,
                    opacity,
                } => {
                    let d = path(points, *closed, &px, &py);
                    let _ = write!(
                        s,
                        r#"<path d="{d}" fill="none" stroke="{color}" stroke-width="{:.2}" stroke-opacity="{opacity}" stroke-linejoin="round" stroke-linecap="round"/>"#,
                        width * f.sx
                    );
                }
                Mark::Scatter {
                    points,
                    color,
                    size,
                    runs,
                } => {
                    let cells: BTreeSet<(i64, i64)> = points
                        .iter()
                        .filter(|p| p[0].is_finite() && p[1].is_finite())
                        .map(|p| {
                            (
                                (px(p[0]) / size).floor() as i64,
                                (py(p[1]) / size).floor() as i64,
                            )
                        })
                        .collect();
                    let mut d = String::with_capacity(cells.len() * 16);
                    if *runs {
                        // Cells are ordered by column, then row: a run is a
                        // stretch of consecutive rows in one column.
                        let mut cells = cells.into_iter().peekable();
                        while let Some((cx, cy)) = cells.next() {
                            let mut rows = 1;
                            while cells.next_if_eq(&(cx, cy + rows)).is_some() {
                                rows += 1;
                            }
                            let _ = write!(
                                d,
                                "M{:.1} {:.1}h{size}v{}h-{size}z",
                                cx as f64 * size,
                                cy as f64 * size,
                                rows as f64 * size
                            );
                        }
                    } else {
                        for (cx, cy) in cells {
                            let _ = write!(
                                d,
                                "M{:.1} {:.1}h{size}v{size}h-{size}z",
                                cx as f64 * size,
                                cy as f64 * size
                            );
                        }
                    }
                    let _ = write!(s, r#"<path d="{d}" fill="{color}"/>"#);
                }
                Mark::Markers {
                    points,
                    color,
                    radius,
                    hollow,
                } => {
                    let paint = if *hollow {
                        format!(r#"fill="none" stroke="{color}" stroke-width="1.5""#)
                    } else {
                        format!(r#"fill="{color}""#)
                    };
                    let _ = write!(s, "<g {paint}>");
                    for p in points
                        .iter()
                        .filter(|p| p[0].is_finite() && p[1].is_finite())
                    {
                        let _ = write!(
                            s,
                            r#"<circle cx="{:.2}" cy="{:.2}" r="{radius}"/>"#,
                            px(p[0]),
                            py(p[1])
                        );
                    }
                    s.push_str("</g>");
                }
                Mark::VLine { x: v, stroke } => {
                    let p = px(*v);
                    let _ = write!(
                        s,
                        r#"<line x1="{p:.2}" y1="{top}" x2="{p:.2}" y2="{}" stroke="{}" stroke-width="{}"{}/>"#,
                        top + ph,
                        stroke.color,
                        stroke.width,
                        if stroke.dashed {
                            r#" stroke-dasharray="6 4""#
                        } else {
                            ""
                        }
                    );
                }
                // Drawn after the clipped group, so labels near the frame
                // stay whole.
                Mark::Text { .. } => {}
                Mark::HLine { y: v, stroke } => {
                    let p = py(*v);
                    let _ = write!(
                        s,
                        r#"<line x1="{LEFT}" y1="{p:.2}" x2="{}" y2="{p:.2}" stroke="{}" stroke-width="{}"{}/>"#,
                        LEFT + pw,
                        stroke.color,
                        stroke.width,
                        if stroke.dashed {
                            r#" stroke-dasharray="6 4""#
                        } else {
                            ""
                        }
                    );
                }
            }
        }
        s.push_str("</g>");
        for mark in &self.marks {
            if let Mark::Text {
                at,
                text,
                offset,
                anchor,
            } = mark
            {
                let _ = write!(
                    s,
                    r#"<text x="{:.2}" y="{:.2}" text-anchor="{}">{}</text>"#,
                    px(at[0]) + offset[0],
                    py(at[1]) + offset[1],
                    anchor.name(),
                    escape(text)
                );
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::svg::{Axis, palette};

    #[test]
    fn dense_scatter_draws_a_column_of_cells_as_one_rectangle() {
        // The cells of the one scatter mark, as `M…z` commands.
        let cells = |dense: bool| -> Vec<String> {
            let mut plot = Plot::new("t", Axis::fit("x", [0.0, 1.0]), Axis::fit("y", [0.0, 1.0]));
            // A vertical stroke, denser than the pixel rows, and a lone point.
            let mut points: Vec<[f64; 2]> =
                (0..=1000).map(|k| [0.5, f64::from(k) / 1000.0]).collect();
            points.push([0.1, 0.5]);
            if dense {
                plot.scatter_dense(points, palette::INK, 1.0, None);
            } else {
                plot.scatter(points, palette::INK, 1.0, None);
            }
            let svg = plot.render();
            let start = svg.find(r#"<path d="M"#).unwrap() + r#"<path d=""#.len();
            let d = &svg[start..start + svg[start..].find('"').unwrap()];
            d.split_inclusive('z').map(str::to_owned).collect()
        };
        let (sparse, dense) = (cells(false), cells(true));
        // The stroke covers the plot's 500 pixel rows' worth of data.
        assert!(sparse.len() > 400, "{}", sparse.len());
        let column = |c: &String| c[..c.find(' ').unwrap()].to_owned();
        assert!(sparse[1..].iter().all(|c| column(c) == column(&sparse[1])));
        assert_ne!(column(&sparse[0]), column(&sparse[1]));
        // Dense: the lone point, then the stroke as one rectangle as tall as
        // the sparse cells of its column.
        assert_eq!(dense.len(), 2, "{dense:?}");
        assert!(dense[0].ends_with("h1v1h-1z"));
        assert_eq!(
            dense[1],
            format!(
                "{}h1v{}h-1z",
                &sparse[1][..sparse[1].find('h').unwrap()],
                sparse.len() - 1
            )
        );
    }

    #[test]
    fn markers_lines_and_labels() {
        let mut plot = Plot::new("t", Axis::fit("x", [0.0, 1.0]), Axis::fit("y", [0.0, 1.0]))
            .size(400.0, 300.0);
        plot.markers(
            vec![[0.5, 0.5], [f64::NAN, 0.0]],
            palette::RED,
            4.0,
            true,
            Some("ring"),
        );
        plot.vline(0.25, Stroke::solid(palette::INK, 1.0), Some("v"));
        plot.text([1.0, 1.0], "A & B", [4.0, 0.0], Anchor::Start);
        let svg = plot.render();
        assert!(svg.contains(r#"width="400" height="300""#));
        // One circle drawn (the NaN is skipped), plus the legend swatch.
        assert_eq!(svg.matches("<circle").count(), 2);
        assert!(svg.contains(r##"<g fill="none" stroke="#D55E00""##));
        // The label is drawn after the clipped marks, so it is never cut.
        let label = svg.find(">A &amp; B</text>").unwrap();
        let clip_end = svg.find(r#"<g clip-path="url(#plot-area)">"#).unwrap();
        assert!(label > clip_end + svg[clip_end..].find("</g>").unwrap());
        assert!(svg.contains(r#"text-anchor="start">A &amp; B"#));
        assert!(svg.contains(">ring</text>") && svg.contains(">v</text>"));
    }
}
