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
pub mod geojson;
pub mod plan;
pub mod plan_json;
pub mod simulation;
pub mod svg;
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
        }
    }

    /// The `Content-Type` header value.
    pub const fn content_type(self) -> &'static str {
        match self {
            Self::Csv => "text/csv; charset=utf-8; header=present",
            other => other.media_type(),
        }
    }

    /// The format named on the command line (`json`, `geojson`, `csv`, `svg`).
    pub fn from_name(name: &str) -> Option<Self> {
        match name {
            "json" => Some(Self::Json),
            "geojson" => Some(Self::GeoJson),
            "csv" => Some(Self::Csv),
            "svg" => Some(Self::Svg),
            "ndjson" => Some(Self::Ndjson),
            _ => None,
        }
    }
}

/// Formats offered for plans, in order of preference.
pub const PLAN_FORMATS: &[Format] = &[Format::Json, Format::GeoJson, Format::Csv, Format::Svg];

/// Formats offered for analyses, in order of preference.
pub const ANALYSIS_FORMATS: &[Format] = &[Format::Json, Format::Csv, Format::Svg];

/// Formats offered for streams.
pub const STREAM_FORMATS: &[Format] = &[Format::Ndjson];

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

fn offered_names(offered: &'static [Format]) -> &'static [&'static str] {
    if offered == PLAN_FORMATS {
        &[
            "application/json",
            "application/geo+json",
            "text/csv",
            "image/svg+xml",
        ]
    } else if offered == ANALYSIS_FORMATS {
        &["application/json", "text/csv", "image/svg+xml"]
    } else {
        &["application/x-ndjson"]
    }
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
