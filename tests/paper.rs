//! `docs/paper/` is exactly what `patrol paper` writes, its figures are SVG
//! documents with what a figure needs, and its numbers agree with the
//! paper's where they should.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::Command;

use serde_json::Value;

const REGENERATE: &str = "cargo run --release -- paper --out docs/paper";

/// The figures the README promises, with the paper's figure number.
const FIGURES: [(&str, u32); 7] = [
    ("fig01-trapping-region.svg", 1),
    ("fig02-bifurcation.svg", 2),
    ("fig06-circle.svg", 6),
    ("fig07-composite-bifurcation.svg", 7),
    ("fig09-polygon.svg", 9),
    ("fig11-lap-length.svg", 11),
    ("fig12-spline.svg", 12),
];

fn committed() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/paper")
}

fn names(dir: &Path) -> BTreeSet<String> {
    std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("reading {}: {e}", dir.display()))
        .map(|entry| entry.unwrap().file_name().into_string().unwrap())
        .collect()
}

fn numbers() -> Value {
    let text = std::fs::read_to_string(committed().join("numbers.json")).unwrap();
    serde_json::from_str(&text).unwrap()
}

fn number(v: &Value, path: &str) -> f64 {
    path.split('.')
        .fold(v, |v, key| &v[key])
        .as_f64()
        .unwrap_or_else(|| panic!("numbers.json has no number at {path}"))
}

#[test]
fn committed_files_are_what_the_command_writes() {
    let out = std::env::temp_dir().join(format!("patrol-paper-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let run = Command::new(env!("CARGO_BIN_EXE_patrol"))
        .args(["paper", "--out"])
        .arg(&out)
        .output()
        .expect("the patrol binary");
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let written = names(&out);
    assert_eq!(
        written,
        names(&committed()),
        "docs/paper holds other files than the command writes; regenerate with `{REGENERATE}`"
    );
    // The command lists what it wrote.
    let listed = String::from_utf8(run.stdout).unwrap();
    assert_eq!(listed.lines().count(), written.len(), "{listed}");
    for name in &written {
        let fresh = std::fs::read(out.join(name)).unwrap();
        let kept = std::fs::read(committed().join(name)).unwrap();
        assert!(
            fresh == kept,
            "docs/paper/{name} is not what the command writes; regenerate with `{REGENERATE}`"
        );
    }
    std::fs::remove_dir_all(&out).unwrap();
}

#[test]
fn every_figure_is_an_svg_document_with_title_axes_and_legend() {
    let files = names(&committed());
    for (name, figure) in FIGURES {
        assert!(files.contains(name), "{name} is missing");
        let text = std::fs::read_to_string(committed().join(name)).unwrap();
        assert!(text.len() < 2_000_000, "{name} is {} bytes", text.len());
        let doc = roxmltree::Document::parse(&text)
            .unwrap_or_else(|e| panic!("{name} is not well-formed XML: {e}"));
        let root = doc.root_element();
        assert_eq!(root.tag_name().name(), "svg", "{name}");
        assert_eq!(
            root.tag_name().namespace(),
            Some("http://www.w3.org/2000/svg"),
            "{name}"
        );
        let texts: Vec<&str> = root
            .descendants()
            .filter(|n| n.has_tag_name("text"))
            .filter_map(|n| n.text())
            .collect();
        let fig = format!("Fig. {figure}:");
        assert!(
            texts.iter().any(|t| t.starts_with(&fig)),
            "{name} has no title naming {fig}"
        );
        let classes = |class: &str| {
            root.descendants()
                .filter(|n| n.attribute("class") == Some(class))
                .count()
        };
        // Fig. 11 has two panels, the others one.
        let panels = if figure == 11 { 2 } else { 1 };
        assert_eq!(classes("axes"), panels, "{name}: axes");
        assert_eq!(classes("legend"), panels, "{name}: legend");
        // Every clip path a mark refers to exists, once.
        let ids: Vec<&str> = root
            .descendants()
            .filter(|n| n.has_tag_name("clipPath"))
            .filter_map(|n| n.attribute("id"))
            .collect();
        assert_eq!(ids.len(), panels, "{name}");
        assert_eq!(
            ids.iter().collect::<BTreeSet<_>>().len(),
            ids.len(),
            "{name}"
        );
    }
}

#[test]
fn numbers_agree_with_the_paper() {
    let n = numbers();
    let lambda1 = number(&n, "henon.lambda1");
    assert!((lambda1 - 0.4192).abs() < 0.003, "λ1 = {lambda1}");
    // det J = −b: the exponents sum to ln |b|.
    let sum = number(&n, "henon.sum");
    assert!((sum - 0.3f64.ln()).abs() < 1e-9, "λ1 + λ2 = {sum}");
    assert!((number(&n, "henon.lambda2") - -1.6232).abs() < 0.003);
    // The Lemma: the waypoints in the stationary frame keep λ1.
    let fixed = number(&n, "fixed_frame.lambda1");
    assert!((fixed - lambda1).abs() < 0.01, "stationary frame {fixed}");
    // Fig. 7 starts with 21 branches.
    for pair in n["branches"]["at"].as_array().unwrap() {
        assert_eq!(pair[1], 21, "{pair}");
    }
    assert_eq!(n["branches"]["figure_min"], 21);
    assert_eq!(n["branches"]["figure_max"], 21);
    // The spline lap at d = 0.6 against the paper's 73.13 m.
    let lap = number(&n, "spline_lap.laps.mean_length");
    assert!((lap / 73.13 - 1.0).abs() < 0.10, "lap {lap} m");
    // Fig. 11: the lap grows with d.
    let sweep: Vec<f64> = n["spline_lap"]["sweep"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p["mean_length"].as_f64().unwrap())
        .collect();
    assert_eq!(sweep.len(), 17);
    assert!(sweep.windows(2).all(|w| w[1] > w[0]), "{sweep:?}");
    // §5.3: the d for 240 s at 0.3 m/s lies near the paper's 0.6.
    let d = number(&n, "recommendation.diameter");
    assert!(d > 0.5 && d < 0.65, "recommended d = {d}");
    let time = number(&n, "recommendation.lap_time");
    assert!((time / 240.0 - 1.0).abs() <= 0.01, "{time} s");
    // Ω is mapped into itself.
    let margin = number(&n, "trapping_region.image_margin");
    assert!(margin > 6e-4 && margin < 1e-3, "margin {margin}");
}

#[test]
fn readme_quotes_the_numbers_and_shows_every_figure() {
    let n = numbers();
    let readme = std::fs::read_to_string(committed().join("README.md")).unwrap();
    assert!(readme.contains(REGENERATE));
    assert!(!readme.contains("{{"), "an unfilled placeholder");
    for (path, decimals) in [
        ("henon.lambda1", 5),
        ("henon.lambda2", 5),
        ("fixed_frame.lambda1", 5),
        ("spline_lap.laps.mean_length", 2),
        ("spline_lap.laps.mean_time", 1),
        ("recommendation.diameter", 3),
    ] {
        let shown = format!("{:.*}", decimals, number(&n, path));
        assert!(
            readme.contains(&shown),
            "README does not show {path} = {shown}"
        );
    }
    for (name, _) in FIGURES {
        assert!(
            readme.contains(&format!("]({name})")),
            "README does not show {name}"
        );
    }
}
