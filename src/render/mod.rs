//! Representations of results: JSON (the wire types), GeoJSON, CSV and SVG.
//! Handlers and the command line share them, so a file written by
//! `patrol plan --format svg` is byte for byte what the service returns.
//!
//! Bodies are written into a buffer of exactly their size, borrowing the
//! computed result instead of copying it into wire types or a
//! `serde_json::Value` tree first, so rendering costs about the body once.
//! Plots are the exception in kind, not in scale: their size is bounded by
//! the pixels, their intermediates by the points drawn.

pub mod analysis;
pub mod export;
pub mod fleet;
pub mod fleet_svg;
pub mod geojson;
pub mod mcap;
pub mod nav2;
pub mod plan;
pub mod plan_json;
pub mod qgc;
pub mod simulation;
pub mod svg;
pub mod vda5050;
mod writer;

pub(crate) use writer::json;

use crate::error::ServiceError;

/// A representation of a result.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// `application/json`: the wire types.
    Json,
    /// `application/geo+json`: a FeatureCollection.
    GeoJson,
    /// `text/csv`: one row per record, with a header.
    Csv,
    /// `image/svg+xml`: a plot.
    Svg,
    /// `application/x-ndjson`: one JSON object per line (streams).
    Ndjson,
    /// A Nav2 (ROS 2) message, as JSON or YAML.
    Nav2(Nav2Message, Syntax),
    /// `application/vnd.vda5050.order+json`: a VDA 5050 2.1 order.
    Vda5050Order,
    /// `application/vnd.vda5050.order+x-ndjson`: VDA 5050 2.1 order
    /// updates, one a line (streams).
    Vda5050OrderUpdates,
    /// `application/vnd.qgroundcontrol.plan+json`: a QGroundControl mission
    /// plan for a rover.
    QgcPlan,
    /// `application/x-mcap`: an MCAP recording with Foxglove schemas.
    Mcap,
}

/// Which Nav2 message an export is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Nav2Message {
    /// `nav_msgs/msg/Path`: stamped poses in the local frame.
    Path,
    /// A `nav2_msgs/action/FollowWaypoints` goal.
    FollowWaypoints,
    /// A `nav2_msgs/action/FollowGPSWaypoints` goal: latitude, longitude
    /// and yaw (geographic plans only).
    FollowGpsWaypoints,
}

/// The syntax of a structured export.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Syntax {
    /// JSON.
    Json,
    /// YAML, as `ros2 topic pub` and `ros2 action send_goal` take it.
    Yaml,
}

impl Format {
    /// The media type.
    pub const fn media_type(self) -> &'static str {
        match self {
            Self::Json => "application/json",
            Self::GeoJson => "application/geo+json",
            Self::Csv => "text/csv",
            Self::Svg => "image/svg+xml",
            Self::Ndjson => "application/x-ndjson",
            Self::Nav2(Nav2Message::Path, Syntax::Json) => "application/vnd.nav2.path+json",
            Self::Nav2(Nav2Message::Path, Syntax::Yaml) => "application/vnd.nav2.path+yaml",
            Self::Nav2(Nav2Message::FollowWaypoints, Syntax::Json) => {
                "application/vnd.nav2.follow-waypoints+json"
            }
            Self::Nav2(Nav2Message::FollowWaypoints, Syntax::Yaml) => {
                "application/vnd.nav2.follow-waypoints+yaml"
            }
            Self::Nav2(Nav2Message::FollowGpsWaypoints, Syntax::Json) => {
                "application/vnd.nav2.follow-gps-waypoints+json"
            }
            Self::Nav2(Nav2Message::FollowGpsWaypoints, Syntax::Yaml) => {
                "application/vnd.nav2.follow-gps-waypoints+yaml"
            }
            Self::Vda5050Order => "application/vnd.vda5050.order+json",
            Self::Vda5050OrderUpdates => "application/vnd.vda5050.order+x-ndjson",
            Self::QgcPlan => "application/vnd.qgroundcontrol.plan+json",
            Self::Mcap => "application/x-mcap",
        }
    }

    /// The `Content-Type` header value.
    pub const fn content_type(self) -> &'static str {
        match self {
            Self::Csv => "text/csv; charset=utf-8; header=present",
            other => other.media_type(),
        }
    }

    /// The format named on the command line (`json`, `geojson`, `csv`, `svg`,
    /// `nav2-path`, `vda5050`, `qgc`, `mcap`, …): the `--format` values.
    pub fn from_name(name: &str) -> Option<Self> {
        match name {
            "json" => Some(Self::Json),
            "geojson" => Some(Self::GeoJson),
            "csv" => Some(Self::Csv),
            "svg" => Some(Self::Svg),
            "ndjson" => Some(Self::Ndjson),
            "nav2-path" => Some(Self::Nav2(Nav2Message::Path, Syntax::Json)),
            "nav2-path-yaml" => Some(Self::Nav2(Nav2Message::Path, Syntax::Yaml)),
            "nav2-waypoints" => Some(Self::Nav2(Nav2Message::FollowWaypoints, Syntax::Json)),
            "nav2-waypoints-yaml" => Some(Self::Nav2(Nav2Message::FollowWaypoints, Syntax::Yaml)),
            "nav2-gps" => Some(Self::Nav2(Nav2Message::FollowGpsWaypoints, Syntax::Json)),
            "nav2-gps-yaml" => Some(Self::Nav2(Nav2Message::FollowGpsWaypoints, Syntax::Yaml)),
            "vda5050" => Some(Self::Vda5050Order),
            "qgc" => Some(Self::QgcPlan),
            "mcap" => Some(Self::Mcap),
            _ => None,
        }
    }
}

/// Formats offered for plans, in order of preference.
pub const PLAN_FORMATS: &[Format] = &[
    Format::Json,
    Format::GeoJson,
    Format::Csv,
    Format::Svg,
    Format::Nav2(Nav2Message::Path, Syntax::Json),
    Format::Nav2(Nav2Message::Path, Syntax::Yaml),
    Format::Nav2(Nav2Message::FollowWaypoints, Syntax::Json),
    Format::Nav2(Nav2Message::FollowWaypoints, Syntax::Yaml),
    Format::Nav2(Nav2Message::FollowGpsWaypoints, Syntax::Json),
    Format::Nav2(Nav2Message::FollowGpsWaypoints, Syntax::Yaml),
    Format::Vda5050Order,
    Format::QgcPlan,
    Format::Mcap,
];

/// Formats offered for simulations, in order of preference.
pub const SIMULATION_FORMATS: &[Format] = &[
    Format::Json,
    Format::GeoJson,
    Format::Csv,
    Format::Svg,
    Format::Mcap,
];

/// Formats offered for fleet plans: JSON and GeoJSON hold every robot, the
/// robot stacks' formats one (`export.robot`).
pub const FLEET_FORMATS: &[Format] = &[
    Format::Json,
    Format::GeoJson,
    Format::Nav2(Nav2Message::Path, Syntax::Json),
    Format::Nav2(Nav2Message::Path, Syntax::Yaml),
    Format::Nav2(Nav2Message::FollowWaypoints, Syntax::Json),
    Format::Nav2(Nav2Message::FollowWaypoints, Syntax::Yaml),
    Format::Nav2(Nav2Message::FollowGpsWaypoints, Syntax::Json),
    Format::Nav2(Nav2Message::FollowGpsWaypoints, Syntax::Yaml),
    Format::Vda5050Order,
    Format::QgcPlan,
    Format::Mcap,
];

/// Formats offered for fleet simulations.
pub const FLEET_SIMULATION_FORMATS: &[Format] = &[Format::Json, Format::Svg, Format::GeoJson];

/// Formats offered for fleet analyses.
pub const FLEET_ANALYSIS_FORMATS: &[Format] = &[Format::Json, Format::Svg];

/// Formats offered for analyses, in order of preference.
pub const ANALYSIS_FORMATS: &[Format] = &[Format::Json, Format::Csv, Format::Svg];

/// Formats offered for streams.
pub const STREAM_FORMATS: &[Format] = &[Format::Ndjson];

/// Formats offered for streams of plans.
pub const PLAN_STREAM_FORMATS: &[Format] = &[Format::Ndjson, Format::Vda5050OrderUpdates];

/// Picks the representation for an `Accept` header (RFC 9110 §12.5.1): the
/// offered format with the highest quality, the most specific matching range
/// deciding each format's quality, ties going to the earlier offer. No
/// header, or an empty one, accepts anything.
///
/// # Errors
/// [`ServiceError::UnsupportedFormat`] when no offered format is acceptable.
pub fn negotiate(accept: Option<&str>, offered: &'static [Format]) -> Result<Format, ServiceError> {
    let accept = accept.map(str::trim).filter(|a| !a.is_empty());
    let Some(accept) = accept else {
        return Ok(offered[0]);
    };
    // (type, subtype, q) per range; malformed ranges are ignored.
    let ranges: Vec<(String, String, f64)> = accept
        .split(',')
        .filter_map(|range| {
            let mut parts = range.split(';');
            let media = parts.next()?.trim().to_ascii_lowercase();
            let (kind, sub) = media.split_once('/')?;
            let mut q = 1.0;
            for param in parts {
                if let Some((k, v)) = param.split_once('=') {
                    if k.trim().eq_ignore_ascii_case("q") {
                        q = v
                            .trim()
                            .parse::<f64>()
                            .ok()
                            .filter(|q| (0.0..=1.0).contains(q))?;
                    }
                }
            }
            Some((kind.trim().to_owned(), sub.trim().to_owned(), q))
        })
        .collect();
    let quality = |format: Format| -> f64 {
        let (kind, sub) = format
            .media_type()
            .split_once('/')
            .unwrap_or(("application", "json"));
        // Specificity: exact 2 > type/* 1 > */* 0.
        let mut best: Option<(u8, f64)> = None;
        for (k, s, q) in &ranges {
            let specificity = if k == kind && s == sub {
                2
            } else if k == kind && s == "*" {
                1
            } else if k == "*" && s == "*" {
                0
            } else {
                continue;
            };
            if best.is_none_or(|(b, _)| specificity > b) {
                best = Some((specificity, *q));
            }
        }
        best.map_or(0.0, |(_, q)| q)
    };
    let mut chosen: Option<(Format, f64)> = None;
    for &format in offered {
        let q = quality(format);
        if q > 0.0 && chosen.is_none_or(|(_, best)| q > best) {
            chosen = Some((format, q));
        }
    }
    chosen
        .map(|(f, _)| f)
        .ok_or_else(|| ServiceError::UnsupportedFormat {
            accepted: accept.chars().take(200).collect(),
            offered: offered_names(offered),
        })
}

/// The media types of a list of offers, for a 406's message.
fn offered_names(offered: &'static [Format]) -> &'static [&'static str] {
    macro_rules! names {
        ($($list:ident),*) => {{
            $(
                if offered == $list {
                    const NAMES: [&str; $list.len()] = {
                        let mut names = [""; $list.len()];
                        let mut i = 0;
                        while i < names.len() {
                            names[i] = $list[i].media_type();
                            i += 1;
                        }
                        names
                    };
                    return &NAMES;
                }
            )*
        }};
    }
    names!(
        PLAN_FORMATS,
        SIMULATION_FORMATS,
        ANALYSIS_FORMATS,
        PLAN_STREAM_FORMATS
    );
    const STREAM: [&str; 1] = [Format::Ndjson.media_type()];
    &STREAM
}

/// A rendered result: its format and bytes.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Rendered {
    /// The format.
    pub format: Format,
    /// The bytes.
    pub body: Vec<u8>,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn negotiation_follows_quality_then_specificity_then_preference() {
        let n = |a: &str| negotiate(Some(a), PLAN_FORMATS);
        assert_eq!(negotiate(None, PLAN_FORMATS).unwrap(), Format::Json);
        assert_eq!(n("*/*").unwrap(), Format::Json);
        assert_eq!(n("text/csv").unwrap(), Format::Csv);
        assert_eq!(n("image/*").unwrap(), Format::Svg);
        assert_eq!(
            n("application/geo+json, application/json;q=0.5").unwrap(),
            Format::GeoJson
        );
        assert_eq!(
            n("text/csv;q=0.2, image/svg+xml;q=0.8").unwrap(),
            Format::Svg
        );
        assert_eq!(n("*/*;q=0.1, text/csv").unwrap(), Format::Csv);
        assert_eq!(
            n("application/*, application/json;q=0").unwrap(),
            Format::GeoJson
        );
        assert!(matches!(
            n("text/html"),
            Err(ServiceError::UnsupportedFormat { .. })
        ));
        assert!(n("*/*;q=0").is_err());
        assert_eq!(
            negotiate(Some("application/x-ndjson"), STREAM_FORMATS).unwrap(),
            Format::Ndjson
        );
        assert!(negotiate(Some("application/json"), STREAM_FORMATS).is_err());
    }
}
