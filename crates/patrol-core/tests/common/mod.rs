//! Helpers shared by the integration tests: hex-float text (Python's
//! `float.hex()` format, `0x1.<13 hex digits>p±e`) and golden-file handling.
//! The paper's case studies are [`patrol_core::paper`]'s.

#![allow(dead_code)]

use std::path::PathBuf;

// The paper's contours under the names the tests import; like the rest of
// this module, not every test crate that includes it uses them.
#[allow(unused_imports)]
pub use patrol_core::paper::{circle as paper_circle, polygon as paper_polygon};

/// Formats `v` exactly, as Python's `float.hex()` does.
pub fn hex(v: f64) -> String {
    let bits = v.to_bits();
    let sign = if bits >> 63 == 1 { "-" } else { "" };
    let exponent = ((bits >> 52) & 0x7ff) as i64;
    let mantissa = bits & ((1u64 << 52) - 1);
    match exponent {
        0 if mantissa == 0 => format!("{sign}0x0.0p+0"),
        0 => format!("{sign}0x0.{mantissa:013x}p-1022"),
        0x7ff => panic!("no hex form for {v}"),
        e => {
            let e = e - 1023;
            let e_sign = if e < 0 { '-' } else { '+' };
            format!("{sign}0x1.{mantissa:013x}p{e_sign}{}", e.abs())
        }
    }
}

/// Parses the output of [`hex`] (or Python's `float.hex()`).
pub fn parse_hex(text: &str) -> f64 {
    let (negative, rest) = match text.strip_prefix('-') {
        Some(rest) => (true, rest),
        None => (false, text),
    };
    let rest = rest
        .strip_prefix("0x")
        .unwrap_or_else(|| panic!("not a hex float: {text}"));
    let (digits, exponent) = rest
        .split_once('p')
        .unwrap_or_else(|| panic!("no exponent: {text}"));
    let (lead, fraction) = digits.split_once('.').unwrap_or((digits, "0"));
    let exponent: i64 = exponent.parse().unwrap();
    let fraction = format!("{fraction:0<13}");
    let mantissa = u64::from_str_radix(&fraction[..13], 16).unwrap();
    let sign = if negative { 1u64 << 63 } else { 0 };
    let bits = match lead {
        "1" => sign | (((exponent + 1023) as u64) << 52) | mantissa,
        "0" => sign | mantissa,
        _ => panic!("unexpected leading digit in {text}"),
    };
    f64::from_bits(bits)
}

/// Path of a golden file under `tests/golden/`.
pub fn golden_path(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/golden")
        .join(name)
}

/// Compares `actual` with the golden file `name`, line by line. With
/// `PATROL_UPDATE_GOLDEN=1` in the environment the file is written instead
/// (and the test fails, so a regenerated golden is never passed silently).
pub fn check_golden(name: &str, header: &str, actual: &[String]) {
    let path = golden_path(name);
    if std::env::var_os("PATROL_UPDATE_GOLDEN").is_some() {
        let mut text = format!("# {header}\n");
        for line in actual {
            text.push_str(line);
            text.push('\n');
        }
        std::fs::write(&path, text).unwrap();
        panic!(
            "wrote {}; rerun without PATROL_UPDATE_GOLDEN",
            path.display()
        );
    }
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| {
        panic!(
            "{}: {e} (generate it with PATROL_UPDATE_GOLDEN=1)",
            path.display()
        )
    });
    let expected: Vec<&str> = text.lines().filter(|l| !l.starts_with('#')).collect();
    assert_eq!(expected.len(), actual.len(), "{name}: line count");
    for (n, (e, a)) in expected.iter().zip(actual).enumerate() {
        assert_eq!(e, a, "{name}: first difference at data line {n}");
    }
}
