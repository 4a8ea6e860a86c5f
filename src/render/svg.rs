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
    /// Ticks at whole numbers only (counts: laps, runs), linear scale.
    pub integer: bool,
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
            integer: false,
        }
    }

    /// A linear axis for counts: from half a unit below the smallest of
    /// `values` to half a unit above the largest (0 to 1 when there are
    /// none), ticked at whole numbers only.
    pub fn counts(label: impl Into<String>, values: impl IntoIterator<Item = u64>) -> Self {
        let (mut min, mut max) = (u64::MAX, 0);
        for v in values {
            min = min.min(v);
            max = max.max(v);
        }
        let (min, max) = if min > max {
            (0.0, 1.0)
        } else {
            (min as f64 - 0.5, max as f64 + 0.5)
        };
        Self {
            min,
            max,
            label: label.into(),
            log: false,
            integer: true,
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
            integer: false,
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
        // 1, 2, 5 × 10^k from 1 up are whole numbers.
        let step = if self.integer { step.max(1.0) } else { step };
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
    placement: LegendPlacement,
    notes: Vec<String>,
}

/// Where a plot's legend goes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LegendPlacement {
    /// Inside the frame, in the corner whose box holds the fewest of the
    /// marks' points. Cheap, but blind to reference lines and to line
    /// segments whose vertices lie outside the corner; the paper's figures
    /// keep it, so they stay as committed.
    #[default]
    Corner,
    /// Where no mark passes: every mark is traced on a grid of 4-pixel
    /// cells (lines along their whole length, reference lines across the
    /// frame), and the legend goes to the free spot inside the frame
    /// farthest from every mark (up to 48 pixels; then the highest, then
    /// the rightmost). With no free spot inside, it goes beside the frame,
    /// which narrows to make room.
    Clear,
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

    /// The frame with `reserved` pixels kept free on its right.
    fn frame(&self, reserved: f64) -> Frame {
        // Each note past the first pushes the plot area down.
        let top = TOP + NOTE * self.notes.len().saturating_sub(1) as f64;
        let (pw, ph) = (
            self.width - LEFT - RIGHT - reserved,
            self.height - top - BOTTOM,
        );
        let (mut x, mut y) = (self.x.clone(), self.y.clone());
        if self.equal_aspect && !x.log && !y.log {
            let scale = (pw / (x.max - x.min)).min(ph / (y.max - y.min));
            let (cx, cy) = (0.5 * (x.min + x.max), 0.5 * (y.min + y.max));
            let (hx, hy) = (0.5 * pw / scale, 0.5 * ph / scale);
            (x.min, x.max, y.min, y.max) = (cx - hx, cx + hx, cy - hy, cy + hy);
        }
        let (x0, x1) = x.range();
        let (y0, y1) = y.range();
        Frame {
            top,
            width: pw,
            height: ph,
            sx: pw / (x1 - x0),
            sy: ph / (y1 - y0),
            x0,
            y1,
            x,
            y,
        }
    }

    /// The frame and, if there is a legend, its box.
    fn layout(&self) -> (Frame, Option<Rect>) {
        let frame = self.frame(0.0);
        let Some((w, h)) = self.legend_size() else {
            return (frame, None);
        };
        match self.placement {
            LegendPlacement::Corner => {
                let (x, y) = self.corner(&frame, w, h);
                (frame, Some(Rect { x, y, w, h }))
            }
            LegendPlacement::Clear => {
                if let Some((x, y)) = Occupancy::of(self, &frame).clearest(&frame, w, h) {
                    return (frame, Some(Rect { x, y, w, h }));
                }
                // Nowhere free inside: beside the frame, which narrows.
                let frame = self.frame(w + LEGEND_GAP);
                let x = LEFT + frame.width + 0.5 * LEGEND_GAP;
                let y = frame.top;
                (frame, Some(Rect { x, y, w, h }))
            }
        }
    }

    /// The legend's width and height in pixels, if it has entries.
    fn legend_size(&self) -> Option<(f64, f64)> {
        if self.legend.is_empty() {
            return None;
        }
        let longest = self
            .legend
            .iter()
            .map(|(_, l)| l.chars().count())
            .max()
            .unwrap_or(0) as f64;
        Some((40.0 + 6.6 * longest, 8.0 + 18.0 * self.legend.len() as f64))
    }

    /// The corner of the frame whose `w` × `h` box holds the fewest of the
    /// marks' points.
    fn corner(&self, f: &Frame, w: f64, h: f64) -> (f64, f64) {
        let (top, pw, ph) = (f.top, f.width, f.height);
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
                let (x, y) = (f.px(p[0]), f.py(p[1]));
                for (count, (cx, cy)) in hidden.iter_mut().zip(corners) {
                    if (cx..=cx + w).contains(&x) && (cy..=cy + h).contains(&y) {
                        *count += 1;
                    }
                }
            }
        }
        let best = (0..4).min_by_key(|&i| hidden[i]).unwrap_or(0);
        corners[best]
    }

    /// Grid, ticks, frame, axis labels, title and notes.
    fn axes(&self, s: &mut String, f: &Frame) {
        let (top, pw, ph) = (f.top, f.width, f.height);
        s.push_str(r#"<g class="axes">"#);
        for (v, label) in f.x.ticks() {
            let p = f.px(v);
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
        for (v, label) in f.y.ticks() {
            let p = f.py(v);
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
            xl = escape(&f.x.label),
            yl = escape(&f.y.label)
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
    }

    /// The marks, clipped to the frame, then the text marks unclipped.
    fn marks(&self, s: &mut String, f: &Frame, clip: &str) {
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

    /// The legend in its box.
    fn legend(&self, s: &mut String, rect: Rect) {
        let Rect { x: lx, y: ly, w, h } = rect;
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
}

/// The plot area in pixels and the map from data to it.
#[derive(Debug, Clone)]
struct Frame {
    /// Top edge; the left edge is [`LEFT`].
    top: f64,
    width: f64,
    height: f64,
    /// The axes as drawn (widened for an equal aspect).
    x: Axis,
    y: Axis,
    /// Pixels per (transformed) unit.
    sx: f64,
    sy: f64,
    /// The transformed left and top ends of the axes.
    x0: f64,
    y1: f64,
}

impl Frame {
    fn px(&self, v: f64) -> f64 {
        LEFT + (self.x.transform(v) - self.x0) * self.sx
    }

    fn py(&self, v: f64) -> f64 {
        self.top + (self.y1 - self.y.transform(v)) * self.sy
    }
}

/// A box in pixels: its top-left corner, width and height.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Rect {
    x: f64,
    y: f64,
    w: f64,
    h: f64,
}

/// Room for a legend put beside the frame, pixels: half between the frame
/// and the legend, half taken from the right margin.
const LEGEND_GAP: f64 = 16.0;
/// Side of an [`Occupancy`] cell, pixels.
const CELL: f64 = 4.0;
/// Clearance beyond which a free legend spot counts as no better, pixels.
const CLEARANCE: f64 = 48.0;

/// Which cells of the frame some mark covers: lines along their whole
/// length (not only at their vertices), reference lines across the frame,
/// points and text boxes with their size.
struct Occupancy {
    columns: usize,
    rows: usize,
    top: f64,
    /// Summed-area table, `(rows + 1) × (columns + 1)`: entry (r, c) counts
    /// the covered cells above row r and left of column c.
    summed: Vec<u32>,
}

impl Occupancy {
    fn of(plot: &Plot, f: &Frame) -> Self {
        let columns = (f.width / CELL).ceil().max(1.0) as usize;
        let rows = (f.height / CELL).ceil().max(1.0) as usize;
        let mut covered = vec![false; columns * rows];
        let mut disc = |x: f64, y: f64, radius: f64| {
            let cell = |v: f64, n: usize| (v / CELL).floor().clamp(0.0, n as f64 - 1.0) as usize;
            let (x, y) = (x - LEFT, y - f.top);
            if x + radius < 0.0 || y + radius < 0.0 {
                return;
            }
            if x - radius > f.width || y - radius > f.height {
                return;
            }
            for r in cell(y - radius, rows)..=cell(y + radius, rows) {
                for c in cell(x - radius, columns)..=cell(x + radius, columns) {
                    covered[r * columns + c] = true;
                }
            }
        };
        let bounds = (LEFT, f.top, LEFT + f.width, f.top + f.height);
        let mut segment = |a: [f64; 2], b: [f64; 2], radius: f64| {
            let Some((a, b)) = clip_segment(a, b, bounds, radius) else {
                return;
            };
            let length = (b[0] - a[0]).hypot(b[1] - a[1]);
            let steps = (length / (0.5 * CELL)).ceil().max(1.0) as usize;
            for k in 0..=steps {
                let t = k as f64 / steps as f64;
                disc(a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1]), radius);
            }
        };
        let pixel = |p: &[f64; 2]| [f.px(p[0]), f.py(p[1])];
        for mark in &plot.marks {
            match mark {
                Mark::Line {
                    points,
                    closed,
                    stroke,
                } => polyline(points, *closed, 0.5 * stroke.width, &pixel, &mut segment),
                Mark::Band {
                    points,
                    closed,
                    width,
                    ..
                } => polyline(points, *closed, 0.5 * width * f.sx, &pixel, &mut segment),
                Mark::Scatter { points, size, .. } => {
                    for p in points
                        .iter()
                        .filter(|p| p[0].is_finite() && p[1].is_finite())
                    {
                        let [x, y] = pixel(p);
                        segment([x, y], [x, y], 0.5 * size);
                    }
                }
                Mark::Markers { points, radius, .. } => {
                    for p in points
                        .iter()
                        .filter(|p| p[0].is_finite() && p[1].is_finite())
                    {
                        let [x, y] = pixel(p);
                        segment([x, y], [x, y], *radius);
                    }
                }
                Mark::HLine { y, stroke } => {
                    let y = f.py(*y);
                    segment([LEFT, y], [LEFT + f.width, y], 0.5 * stroke.width);
                }
                Mark::VLine { x, stroke } => {
                    let x = f.px(*x);
                    segment([x, f.top], [x, f.top + f.height], 0.5 * stroke.width);
                }
                Mark::Text {
                    at,
                    text,
                    offset,
                    anchor,
                } => {
                    // 12-pixel text: about 6.6 pixels a character, the
                    // baseline 3 pixels above its bottom.
                    let width = 6.6 * text.chars().count() as f64;
                    let [x, y] = pixel(at);
                    let x = x + offset[0]
                        - match anchor {
                            Anchor::Start => 0.0,
                            Anchor::Middle => 0.5 * width,
                            Anchor::End => width,
                        };
                    let y = y + offset[1] - 4.0;
                    segment([x, y], [x + width, y], 7.0);
                }
            }
        }
        let mut summed = vec![0u32; (rows + 1) * (columns + 1)];
        for r in 0..rows {
            for c in 0..columns {
                summed[(r + 1) * (columns + 1) + c + 1] = u32::from(covered[r * columns + c])
                    + summed[r * (columns + 1) + c + 1]
                    + summed[(r + 1) * (columns + 1) + c]
                    - summed[r * (columns + 1) + c];
            }
        }
        Self {
            columns,
            rows,
            top: f.top,
            summed,
        }
    }

    /// Covered cells that a `w` × `h` box at pixel (x, y), grown by
    /// `margin` on every side, touches.
    fn hits(&self, x: f64, y: f64, w: f64, h: f64, margin: f64) -> u32 {
        let span = |lo: f64, hi: f64, n: usize| {
            let first = (lo / CELL).floor().clamp(0.0, n as f64) as usize;
            let last = (hi / CELL).ceil().clamp(0.0, n as f64) as usize;
            (first, last.max(first))
        };
        let (c0, c1) = span(x - LEFT - margin, x - LEFT + w + margin, self.columns);
        let (r0, r1) = span(y - self.top - margin, y - self.top + h + margin, self.rows);
        let at = |r: usize, c: usize| self.summed[r * (self.columns + 1) + c];
        at(r1, c1) + at(r0, c0) - at(r0, c1) - at(r1, c0)
    }

    /// The spot inside the frame for a `w` × `h` box that no mark touches,
    /// the farthest from every mark up to [`CLEARANCE`], the highest and
    /// then the rightmost among equals; `None` if every spot is touched.
    fn clearest(&self, f: &Frame, w: f64, h: f64) -> Option<(f64, f64)> {
        let (x_min, x_max) = (LEFT + 8.0, LEFT + f.width - w - 8.0);
        let (y_min, y_max) = (f.top + 8.0, f.top + f.height - h - 8.0);
        if x_max < x_min || y_max < y_min {
            return None;
        }
        let steps = |lo: f64, hi: f64| ((hi - lo) / CELL).floor() as usize;
        let mut best: Option<(f64, (f64, f64))> = None;
        for j in 0..=steps(y_min, y_max) {
            let y = y_min + CELL * j as f64;
            // Right to left, so the rightmost spot wins a tie.
            for i in (0..=steps(x_min, x_max)).rev() {
                let x = x_min + CELL * i as f64;
                if self.hits(x, y, w, h, 0.0) > 0 {
                    continue;
                }
                let mut clearance = 0.0;
                while clearance < CLEARANCE && self.hits(x, y, w, h, clearance + CELL) == 0 {
                    clearance += CELL;
                }
                if best.is_none_or(|(c, _)| clearance > c) {
                    best = Some((clearance, (x, y)));
                }
            }
        }
        best.map(|(_, spot)| spot)
    }
}

/// Feeds the pixel segments of a polyline to `segment`, skipping points that
/// are not finite.
fn polyline(
    points: &[[f64; 2]],
    closed: bool,
    radius: f64,
    pixel: &impl Fn(&[f64; 2]) -> [f64; 2],
    segment: &mut impl FnMut([f64; 2], [f64; 2], f64),
) {
    let finite: Vec<[f64; 2]> = points
        .iter()
        .filter(|p| p[0].is_finite() && p[1].is_finite())
        .map(pixel)
        .collect();
    for pair in finite.windows(2) {
        segment(pair[0], pair[1], radius);
    }
    if let [single] = finite.as_slice() {
        segment(*single, *single, radius);
    }
    if closed && finite.len() > 2 {
        segment(finite[finite.len() - 1], finite[0], radius);
    }
}

/// The part of segment a–b within `radius` of the box
/// `(left, top, right, bottom)` (Liang–Barsky), if any.
fn clip_segment(
    a: [f64; 2],
    b: [f64; 2],
    (left, top, right, bottom): (f64, f64, f64, f64),
    radius: f64,
) -> Option<([f64; 2], [f64; 2])> {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for (p, q) in [
        (-dx, a[0] - (left - radius)),
        (dx, (right + radius) - a[0]),
        (-dy, a[1] - (top - radius)),
        (dy, (bottom + radius) - a[1]),
    ] {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else {
            let t = q / p;
            if p < 0.0 {
                t0 = t0.max(t);
            } else {
                t1 = t1.min(t);
            }
        }
    }
    (t0 <= t1 && t0.is_finite() && t1.is_finite()).then(|| {
        (
            [a[0] + t0 * dx, a[1] + t0 * dy],
            [a[0] + t1 * dx, a[1] + t1 * dy],
        )
    })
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

/// Reading a rendered plot back, for tests.
#[cfg(test)]
pub(crate) mod inspect {
    use super::clip_segment;

    /// The number after ` name="` in `tag`.
    fn attr(tag: &str, name: &str) -> Option<f64> {
        let key = format!(" {name}=\"");
        let start = tag.find(&key)? + key.len();
        tag[start..start + tag[start..].find('"')?].parse().ok()
    }

    /// The legend's box `[x, y, width, height]` in pixels.
    pub(crate) fn legend_box(svg: &str) -> Option<[f64; 4]> {
        let start = svg.find(r#"<g class="legend"><rect "#)?;
        let tag = &svg[start..start + svg[start..].find("/>")?];
        Some([
            attr(tag, "x")?,
            attr(tag, "y")?,
            attr(tag, "width")?,
            attr(tag, "height")?,
        ])
    }

    /// The plot area's clip box `[x, y, width, height]` in pixels.
    pub(crate) fn clip_box(svg: &str) -> Option<[f64; 4]> {
        let start = svg.find("<clipPath ")?;
        let start = start + svg[start..].find("<rect ")?;
        let tag = &svg[start..start + svg[start..].find("/>")?];
        Some([
            attr(tag, "x")?,
            attr(tag, "y")?,
            attr(tag, "width")?,
            attr(tag, "height")?,
        ])
    }

    /// The segments of a path's `d` (`M`, `L`, `h`, `v`, `z` commands).
    fn path_segments(d: &str) -> Vec<([f64; 2], [f64; 2])> {
        let mut segments = Vec::new();
        let (mut at, mut start) = ([0.0; 2], [0.0; 2]);
        let mut rest = d;
        while let Some(command) = rest.chars().next() {
            let end = rest[1..]
                .find(|c: char| c.is_ascii_alphabetic())
                .map_or(rest.len(), |i| i + 1);
            let numbers: Vec<f64> = rest[1..end]
                .split_whitespace()
                .filter_map(|n| n.parse().ok())
                .collect();
            let next = match (command, numbers.as_slice()) {
                ('M', [x, y]) => {
                    start = [*x, *y];
                    at = start;
                    None
                }
                ('L', [x, y]) => Some([*x, *y]),
                ('h', [dx]) => Some([at[0] + dx, at[1]]),
                ('v', [dy]) => Some([at[0], at[1] + dy]),
                ('z' | 'Z', []) => Some(start),
                other => panic!("unexpected path command {other:?}"),
            };
            if let Some(p) = next {
                segments.push((at, p));
                at = p;
            }
            rest = &rest[end..];
        }
        segments
    }

    /// How many drawn marks (path segments, lines, circles) touch the
    /// legend's box: zero when the legend hides nothing.
    pub(crate) fn marks_under_legend(svg: &str) -> usize {
        let Some([x, y, w, h]) = legend_box(svg) else {
            return 0;
        };
        let bounds = (x, y, x + w, y + h);
        let marks = &svg[svg.find("<g clip-path=").unwrap_or(0)
            ..svg.find(r#"<g class="legend">"#).unwrap_or(svg.len())];
        let mut under = 0;
        for element in marks.split('<').skip(1) {
            if let Some(tag) = element.strip_prefix("path ") {
                let d = &tag[tag.find("d=\"").unwrap() + 3..];
                let d = &d[..d.find('"').unwrap()];
                under += path_segments(d)
                    .into_iter()
                    .filter(|&(a, b)| clip_segment(a, b, bounds, 0.0).is_some())
                    .count();
            } else if element.starts_with("line ") {
                let [x1, y1, x2, y2] = ["x1", "y1", "x2", "y2"].map(|n| attr(element, n).unwrap());
                under += usize::from(clip_segment([x1, y1], [x2, y2], bounds, 0.0).is_some());
            } else if element.starts_with("circle ") {
                let [cx, cy, r] = ["cx", "cy", "r"].map(|n| attr(element, n).unwrap());
                under += usize::from(clip_segment([cx, cy], [cx, cy], bounds, r).is_some());
            }
        }
        under
    }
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
            integer: false,
        };
        let ticks = a.ticks();
        let labels: Vec<&str> = ticks.iter().map(|(_, l)| l.as_str()).collect();
        assert_eq!(labels, ["-4", "-2", "0", "2", "4", "6"]);
        let a = Axis {
            min: 0.0,
            max: 0.35,
            label: String::new(),
            log: false,
            integer: false,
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

    #[test]
    fn count_axes_tick_whole_numbers() {
        let labels = |a: Axis| -> Vec<String> { a.ticks().into_iter().map(|(_, l)| l).collect() };
        let laps = Axis::counts("lap", [0, 1, 2]);
        assert_eq!((laps.min, laps.max), (-0.5, 2.5));
        assert_eq!(labels(laps), ["0", "1", "2"]);
        assert_eq!(
            labels(Axis::counts("lap", 0..=40)),
            ["0", "10", "20", "30", "40"]
        );
        let none = Axis::counts("lap", []);
        assert_eq!((none.min, none.max), (0.0, 1.0));
        assert_eq!(labels(none), ["0", "1"]);
        // The same range as a plain axis is ticked at halves.
        let mut halves = Axis::counts("lap", [0, 1, 2]);
        halves.integer = false;
        assert_eq!(labels(halves)[1], "0.0");
    }

    /// Reference lines near the top and bottom edges, and a diagonal whose
    /// only vertices are the frame's corners: the corner rule sees none of
    /// them, the clear rule sees all three.
    fn crossed_corners(placement: LegendPlacement) -> String {
        let mut plot = Plot::new("t", Axis::fit("x", [0.0, 1.0]), Axis::fit("y", [0.0, 1.0]))
            .legend_placement(placement);
        let stroke = Stroke::solid(palette::INK, 1.0);
        plot.hline(0.97, stroke, Some("high"));
        plot.hline(0.03, stroke, Some("low"));
        plot.line(
            vec![[-0.05, -0.05], [1.05, 1.05]],
            false,
            stroke,
            Some("diagonal"),
        );
        plot.line(vec![[-0.05, 1.05], [1.05, -0.05]], false, stroke, None);
        plot.render()
    }

    #[test]
    fn clear_legend_avoids_lines_the_corner_rule_cannot_see() {
        let corner = crossed_corners(LegendPlacement::Corner);
        assert!(inspect::marks_under_legend(&corner) > 0);
        let clear = crossed_corners(LegendPlacement::Clear);
        assert_eq!(inspect::marks_under_legend(&clear), 0);
        // Inside the frame, which keeps its full width.
        let [x, y, w, h] = inspect::legend_box(&clear).unwrap();
        let [fx, fy, fw, fh] = inspect::clip_box(&clear).unwrap();
        assert_eq!(fw, 800.0 - LEFT - RIGHT);
        assert!(x >= fx && x + w <= fx + fw && y >= fy && y + h <= fy + fh);
        // Nothing else moves: the marks are drawn as with the corner rule.
        let marks = |svg: &str| {
            svg[svg.find("<g clip-path=").unwrap()..svg.find(r#"<g class="legend">"#).unwrap()]
                .to_owned()
        };
        assert_eq!(marks(&clear), marks(&corner));
    }

    #[test]
    fn clear_legend_with_no_free_spot_goes_beside_a_narrower_frame() {
        let mut plot = Plot::new("t", Axis::fit("x", [0.0, 1.0]), Axis::fit("y", [0.0, 1.0]))
            .legend_placement(LegendPlacement::Clear);
        // Horizontal lines 0.02 apart: no legend fits between two.
        for k in 0..=50 {
            let y = f64::from(k) / 50.0;
            plot.hline(y, Stroke::solid(palette::GRID, 1.0), None);
        }
        plot.line(
            vec![[0.0, 0.0], [1.0, 1.0]],
            false,
            Stroke::solid(palette::BLUE, 1.0),
            Some("a line"),
        );
        let svg = plot.render();
        assert_eq!(inspect::marks_under_legend(&svg), 0);
        let [x, y, w, _] = inspect::legend_box(&svg).unwrap();
        let [fx, fy, fw, _] = inspect::clip_box(&svg).unwrap();
        // The box is written to 0.1 pixel.
        let near = |a: f64, b: f64| (a - b).abs() < 0.1;
        assert!(near(fw, 800.0 - LEFT - RIGHT - w - LEGEND_GAP), "{fw}");
        assert!(
            near(x, fx + fw + 0.5 * LEGEND_GAP) && near(y, fy),
            "{x} {y}"
        );
        assert!(near(x + w, 800.0 - RIGHT - 0.5 * LEGEND_GAP));
    }
}
