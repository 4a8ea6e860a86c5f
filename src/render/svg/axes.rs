//! Axes: the range, scale and ticks of each ([`Axis`]), and the grid,
//! ticks, frame outline, axis labels, title and notes drawn around the marks.

use std::fmt::Write as _;

use super::frame::{Frame, LEFT, NOTE};
use super::{Plot, escape, palette};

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

    pub(super) fn transform(&self, v: f64) -> f64 {
        if self.log {
            v.max(f64::MIN_POSITIVE).log10()
        } else {
            v
        }
    }

    pub(super) fn range(&self) -> (f64, f64) {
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

impl Plot {
    /// Grid, ticks, frame, axis labels, title and notes.
    pub(super) fn axes(&self, s: &mut String, f: &Frame) {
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
}
