//! A small SVG plotter: axes with ticks and labels, a title, a legend, and a
//! few kinds of marks (lines, bands, scatter, markers, reference lines, text).
//! Enough for the plan, bifurcation and Lyapunov plots and the paper's
//! figures, readable and self-contained; [`stack`] puts panels one above the
//! other in one document.
//!
//! Scatter marks are binned to the pixel grid before drawing, so a plot of a
//! million points costs at most one square per pixel.

use std::collections::BTreeSet;
use std::fmt::Write as _;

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

/// One axis: its range, label and scale.
#[derive(Debug, Clone)]
pub struct Axis {
    /// Smallest value shown.
    pub min: f64,
    /// Largest value shown.
    pub max: f64,
    /// Label, with its unit.
    pub label: String,
    /// Base-10 logarithmic scale (values must be positive).
    pub log: bool,
}

impl Axis {
    /// A linear axis over the range of `values`, padded by 5 % (a flat range
    /// gets ±1).
    pub fn fit(label: impl Into<String>, values: impl IntoIterator<Item = f64>) -> Self {
        let (mut min, mut max) = (f64::INFINITY, f64::NEG_INFINITY);
        for v in values.into_iter().filter(|v| v.is_finite()) {
            min = min.min(v);
            max = max.max(v);
        }
        if !min.is_finite() {
            (min, max) = (0.0, 1.0);
        }
        let pad = if max > min { 0.05 * (max - min) } else { 1.0 };
        Self {
            min: min - pad,
            max: max + pad,
            label: label.into(),
            log: false,
        }
    }

    /// A logarithmic axis over `[min, max]`, both positive.
    pub fn log(label: impl Into<String>, min: f64, max: f64) -> Self {
        let min = min.max(f64::MIN_POSITIVE);
        Self {
            min,
            max: if max > min { max } else { min * 10.0 },
            label: label.into(),
            log: true,
        }
    }

    fn transform(&self, v: f64) -> f64 {
        if self.log {
            v.max(f64::MIN_POSITIVE).log10()
        } else {
            v
        }
    }

    fn range(&self) -> (f64, f64) {
        (self.transform(self.min), self.transform(self.max))
    }

    /// Tick positions (data values) and their labels.
    fn ticks(&self) -> Vec<(f64, String)> {
        if self.log {
            let (lo, hi) = self.range();
            let (first, last) = (lo.ceil() as i32, hi.floor() as i32);
            let stride = ((last - first) / 8 + 1).max(1);
            return (first..=last)
                .step_by(stride as usize)
                .map(|k| {
                    let v = 10f64.powi(k);
                    let label = if (0..=4).contains(&k) {
                        format!("{v}")
                    } else {
                        format!("1e{k}")
                    };
                    (v, label)
                })
                .collect();
        }
        let span = self.max - self.min;
        let raw = span / 6.0;
        let magnitude = 10f64.powf(raw.log10().floor());
        let step = [1.0, 2.0, 5.0, 10.0]
            .iter()
            .map(|m| m * magnitude)
            .find(|s| *s >= raw)
            .unwrap_or(10.0 * magnitude);
        let decimals = (-step.log10().floor()).max(0.0) as usize;
        let mut ticks = Vec::new();
        let mut k = (self.min / step).ceil();
        while k * step <= self.max + step * 1e-9 && ticks.len() < 50 {
            let v = k * step;
            let label = format!(
                "{:.*}",
                decimals,
                if v.abs() < step * 1e-9 { 0.0 } else { v }
            );
            ticks.push((v, label));
            k += 1.0;
        }
        ticks
    }
}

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
enum Mark {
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
    fn points(&self) -> Option<&[[f64; 2]]> {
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

#[derive(Debug, Clone)]
enum Swatch {
    Line(Stroke),
    Band(&'static str, f64),
    Dot(&'static str),
    /// A marker: colour, radius, hollow.
    Marker(&'static str, f64, bool),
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
    notes: Vec<String>,
}

const LEFT: f64 = 72.0;
const RIGHT: f64 = 24.0;
const TOP: f64 = 44.0;
/// Height of a note line under the title, pixels.
const NOTE: f64 = 13.0;
const BOTTOM: f64 = 56.0;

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

    /// A line of text under the title.
    pub fn note(&mut self, text: impl Into<String>) {
        self.notes.push(text.into());
    }

    /// The SVG document.
    pub fn render(&self) -> String {
        self.render_at(None)
    }

    /// The document, or with `panel = Some((i, y))` a nested `<svg>` placed
    /// `y` pixels down whose clip path is named after `i`.
    fn render_at(&self, panel: Option<(usize, f64)>) -> String {
        // Each note past the first pushes the plot area down.
        let top = TOP + NOTE * self.notes.len().saturating_sub(1) as f64;
        let (pw, ph) = (self.width - LEFT - RIGHT, self.height - top - BOTTOM);
        let (mut x, mut y) = (self.x.clone(), self.y.clone());
        if self.equal_aspect && !x.log && !y.log {
            let scale = (pw / (x.max - x.min)).min(ph / (y.max - y.min));
            let (cx, cy) = (0.5 * (x.min + x.max), 0.5 * (y.min + y.max));
            let (hx, hy) = (0.5 * pw / scale, 0.5 * ph / scale);
            (x.min, x.max, y.min, y.max) = (cx - hx, cx + hx, cy - hy, cy + hy);
        }
        let (x0, x1) = x.range();
        let (y0, y1) = y.range();
        let sx = pw / (x1 - x0);
        let sy = ph / (y1 - y0);
        let px = |v: f64| LEFT + (x.transform(v) - x0) * sx;
        let py = |v: f64| top + (y1 - y.transform(v)) * sy;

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
        let _ = write!(
            s,
            r#"<rect width="100%" height="100%" fill="white"/><defs><clipPath id="{clip}"><rect x="{LEFT}" y="{top}" width="{pw}" height="{ph}"/></clipPath></defs>"#
        );
        // Grid and ticks.
        s.push_str(r#"<g class="axes">"#);
        for (v, label) in x.ticks() {
            let p = px(v);
            let _ = write!(
                s,
                r#"<line x1="{p:.2}" y1="{top}" x2="{p:.2}" y2="{b}" stroke="{g}"/><line x1="{p:.2}" y1="{b}" x2="{p:.2}" y2="{t}" stroke="{ink}"/><text x="{p:.2}" y="{ty}" text-anchor="middle">{l}</text>"#,
                b = top + ph,
                t = top + ph + 5.0,
                ty = top + ph + 18.0,
                g = palette::GRID,
                ink = palette::INK,
                l = escape(&label)
            );
        }
        for (v, label) in y.ticks() {
            let p = py(v);
            let _ = write!(
                s,
                r#"<line x1="{LEFT}" y1="{p:.2}" x2="{r}" y2="{p:.2}" stroke="{g}"/><line x1="{l5}" y1="{p:.2}" x2="{LEFT}" y2="{p:.2}" stroke="{ink}"/><text x="{tx}" y="{ty:.2}" text-anchor="end">{l}</text>"#,
                r = LEFT + pw,
                l5 = LEFT - 5.0,
                tx = LEFT - 8.0,
                ty = p + 4.0,
                g = palette::GRID,
                ink = palette::INK,
                l = escape(&label)
            );
        }
        let _ = write!(
            s,
            r#"<rect x="{LEFT}" y="{top}" width="{pw}" height="{ph}" fill="none" stroke="{ink}"/><text x="{cx}" y="{bx}" text-anchor="middle">{xl}</text><text transform="translate(18 {cy}) rotate(-90)" text-anchor="middle">{yl}</text></g>"#,
            ink = palette::INK,
            cx = LEFT + pw / 2.0,
            bx = self.height - 14.0,
            cy = top + ph / 2.0,
            xl = escape(&x.label),
            yl = escape(&y.label)
        );
        let _ = write!(
            s,
            r#"<text x="{LEFT}" y="20" font-size="15" font-weight="bold">{}</text>"#,
            escape(&self.title)
        );
        for (i, note) in self.notes.iter().enumerate() {
            let _ = write!(
                s,
                r##"<text x="{LEFT}" y="{}" fill="#555">{}</text>"##,
                35.0 + NOTE * i as f64,
                escape(note)
            );
        }

        // Marks, clipped to the plot area.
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
                        width * sx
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

        // Legend, inside the frame, in the corner that hides the fewest marks.
        if !self.legend.is_empty() {
            let longest = self
                .legend
                .iter()
                .map(|(_, l)| l.chars().count())
                .max()
                .unwrap_or(0) as f64;
            let (w, h) = (40.0 + 6.6 * longest, 8.0 + 18.0 * self.legend.len() as f64);
            let corners = [
                (LEFT + pw - w - 8.0, top + 8.0),
                (LEFT + 8.0, top + 8.0),
                (LEFT + pw - w - 8.0, top + ph - h - 8.0),
                (LEFT + 8.0, top + ph - h - 8.0),
            ];
            let mut hidden = [0usize; 4];
            for points in self.marks.iter().filter_map(Mark::points) {
                // A sample of each mark's points is enough to rank corners.
                let stride = (points.len() / 4096).max(1);
                for p in points.iter().step_by(stride) {
                    let (x, y) = (px(p[0]), py(p[1]));
                    for (count, (cx, cy)) in hidden.iter_mut().zip(corners) {
                        if (cx..=cx + w).contains(&x) && (cy..=cy + h).contains(&y) {
                            *count += 1;
                        }
                    }
                }
            }
            let best = (0..4).min_by_key(|&i| hidden[i]).unwrap_or(0);
            let (lx, ly) = corners[best];
            let _ = write!(
                s,
                r##"<g class="legend"><rect x="{lx:.1}" y="{ly:.1}" width="{w:.1}" height="{h:.1}" fill="white" fill-opacity="0.9" stroke="#999"/>"##
            );
            for (i, (swatch, label)) in self.legend.iter().enumerate() {
                let cy = ly + 13.0 + 18.0 * i as f64;
                match swatch {
                    Swatch::Line(st) => {
                        let _ = write!(
                            s,
                            r#"<line x1="{:.1}" y1="{cy:.1}" x2="{:.1}" y2="{cy:.1}" stroke="{}" stroke-width="{}"{}/>"#,
                            lx + 8.0,
                            lx + 30.0,
                            st.color,
                            st.width.max(1.5),
                            if st.dashed {
                                r#" stroke-dasharray="6 4""#
                            } else {
                                ""
                            }
                        );
                    }
                    Swatch::Band(color, opacity) => {
                        let _ = write!(
                            s,
                            r#"<rect x="{:.1}" y="{:.1}" width="22" height="10" fill="{color}" fill-opacity="{opacity}"/>"#,
                            lx + 8.0,
                            cy - 5.0
                        );
                    }
                    Swatch::Dot(color) => {
                        let _ = write!(
                            s,
                            r#"<circle cx="{:.1}" cy="{cy:.1}" r="3" fill="{color}"/>"#,
                            lx + 19.0
                        );
                    }
                    Swatch::Marker(color, radius, hollow) => {
                        let paint = if *hollow {
                            format!(r#"fill="none" stroke="{color}" stroke-width="1.5""#)
                        } else {
                            format!(r#"fill="{color}""#)
                        };
                        let _ = write!(
                            s,
                            r#"<circle cx="{:.1}" cy="{cy:.1}" r="{}" {paint}/>"#,
                            lx + 19.0,
                            radius.min(6.0)
                        );
                    }
                }
                let _ = write!(
                    s,
                    r#"<text x="{:.1}" y="{:.1}">{}</text>"#,
                    lx + 36.0,
                    cy + 4.0,
                    escape(label)
                );
            }
            s.push_str("</g>");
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

fn path(
    points: &[[f64; 2]],
    closed: bool,
    px: &impl Fn(f64) -> f64,
    py: &impl Fn(f64) -> f64,
) -> String {
    let mut d = String::with_capacity(points.len() * 14);
    for (i, p) in points.iter().enumerate() {
        let _ = write!(
            d,
            "{}{:.2} {:.2}",
            if i == 0 { 'M' } else { 'L' },
            px(p[0]),
            py(p[1])
        );
    }
    if closed && !points.is_empty() {
        d.push('Z');
    }
    d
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
    fn linear_ticks_are_round_numbers_in_range() {
        let a = Axis {
            min: -5.3,
            max: 6.1,
            label: String::new(),
            log: false,
        };
        let ticks = a.ticks();
        let labels: Vec<&str> = ticks.iter().map(|(_, l)| l.as_str()).collect();
        assert_eq!(labels, ["-4", "-2", "0", "2", "4", "6"]);
        let a = Axis {
            min: 0.0,
            max: 0.35,
            label: String::new(),
            log: false,
        };
        assert_eq!(a.ticks()[1].1, "0.1");
    }

    #[test]
    fn log_ticks_are_powers_of_ten() {
        let a = Axis::log("n", 1.0, 1e6);
        let labels: Vec<String> = a.ticks().into_iter().map(|(_, l)| l).collect();
        assert_eq!(labels, ["1", "10", "100", "1000", "10000", "1e5", "1e6"]);
    }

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
