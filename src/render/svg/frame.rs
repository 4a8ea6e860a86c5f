//! The frame: the plot area inside the margins, and the map from data to
//! pixels.

use super::{Axis, Plot};

pub(super) const LEFT: f64 = 72.0;
pub(super) const RIGHT: f64 = 24.0;
const TOP: f64 = 44.0;
/// Height of a note line under the title, pixels.
pub(super) const NOTE: f64 = 13.0;
const BOTTOM: f64 = 56.0;

/// The plot area in pixels and the map from data to it.
#[derive(Debug, Clone)]
pub(super) struct Frame {
    /// Top edge; the left edge is [`LEFT`].
    pub(super) top: f64,
    pub(super) width: f64,
    pub(super) height: f64,
    /// The axes as drawn (widened for an equal aspect).
    pub(super) x: Axis,
    pub(super) y: Axis,
    /// Pixels per (transformed) unit.
    pub(super) sx: f64,
    sy: f64,
    /// The transformed left and top ends of the axes.
    x0: f64,
    y1: f64,
}

impl Frame {
    pub(super) fn px(&self, v: f64) -> f64 {
        LEFT + (self.x.transform(v) - self.x0) * self.sx
    }

    pub(super) fn py(&self, v: f64) -> f64 {
        self.top + (self.y1 - self.y.transform(v)) * self.sy
    }
}

impl Plot {
    /// The frame with `reserved` pixels kept free on its right.
    pub(super) fn frame(&self, reserved: f64) -> Frame {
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
}
