//! The legend: its entries' swatches, where it goes ([`LegendPlacement`])
//! and how the frame makes room for it, and its drawing.

use std::fmt::Write as _;

use super::frame::{Frame, LEFT};
use super::marks::{Mark, Stroke};
use super::occupancy::Occupancy;
use super::{Plot, escape};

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

#[derive(Debug, Clone)]
pub(super) enum Swatch {
    Line(Stroke),
    Band(&'static str, f64),
    Dot(&'static str),
    /// A marker: colour, radius, hollow.
    Marker(&'static str, f64, bool),
}

/// A box in pixels: its top-left corner, width and height.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Rect {
    x: f64,
    y: f64,
    w: f64,
    h: f64,
}

/// Room for a legend put beside the frame, pixels: half between the frame
/// and the legend, half taken from the right margin.
const LEGEND_GAP: f64 = 16.0;

impl Plot {
    /// The frame and, if there is a legend, its box.
    pub(super) fn layout(&self) -> (Frame, Option<Rect>) {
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

    /// The legend in its box.
    pub(super) fn legend(&self, s: &mut String, rect: Rect) {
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::svg::frame::RIGHT;
    use crate::render::svg::{Axis, Stroke, inspect, palette};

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
