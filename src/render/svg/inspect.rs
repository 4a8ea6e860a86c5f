//! Reading a rendered plot back, for tests.

use super::path::clip_segment;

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
