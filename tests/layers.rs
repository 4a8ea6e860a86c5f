//! The layers import only downwards: the transports (`http/`, `grpc/`) and
//! the command line (`cli/`) sit on `service/`, which knows none of them;
//! neither transport nor the command line reaches into another. Checked on
//! the source text, so a new import that breaks the rule fails here.

use std::path::{Path, PathBuf};

/// Modules and what they must not import.
const RULES: &[(&str, &[&str])] = &[
    ("grpc", &["http", "cli"]),
    ("cli", &["http", "grpc"]),
    ("tls.rs", &["http", "grpc", "cli"]),
    ("service", &["http", "grpc", "cli", "startup"]),
    ("domain", &["http", "grpc", "cli", "service", "startup"]),
    ("wire", &["http", "grpc", "cli", "service", "startup"]),
    ("render", &["http", "grpc", "cli", "service", "startup"]),
    ("http", &["grpc", "cli"]),
];

fn sources(path: &Path) -> Vec<PathBuf> {
    if path.is_file() {
        return vec![path.to_owned()];
    }
    let mut files = Vec::new();
    for entry in std::fs::read_dir(path).unwrap() {
        files.extend(sources(&entry.unwrap().path()));
    }
    files.retain(|f| f.extension().is_some_and(|e| e == "rs"));
    files
}

/// Whether `line` names `module` of this crate as a path.
fn names(line: &str, module: &str) -> bool {
    let code = line.split("//").next().unwrap_or("");
    let grouped = ["crate::{", "patrol::{"].iter().any(|root| {
        code.split(root).skip(1).any(|group| {
            group
                .split('}')
                .next()
                .unwrap_or("")
                .split(',')
                .any(|item| {
                    let item = item.trim();
                    item == module || item.starts_with(&format!("{module}::"))
                })
        })
    });
    grouped
        || [
            format!("crate::{module}::"),
            format!("crate::{module};"),
            format!("crate::{module},"),
            format!("patrol::{module}::"),
        ]
        .iter()
        .any(|p| code.contains(p.as_str()))
}

#[test]
fn layers_import_only_downwards() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut broken = Vec::new();
    for (module, forbidden) in RULES {
        let files = sources(&src.join(module));
        assert!(!files.is_empty(), "no sources under src/{module}");
        for file in files {
            let text = std::fs::read_to_string(&file).unwrap();
            for (n, line) in text.lines().enumerate() {
                for other in *forbidden {
                    if names(line, other) {
                        broken.push(format!(
                            "{}:{}: imports {other}: {}",
                            file.strip_prefix(&src).unwrap().display(),
                            n + 1,
                            line.trim()
                        ));
                    }
                }
            }
        }
    }
    assert!(
        broken.is_empty(),
        "imports against the layering:\n{}",
        broken.join("\n")
    );
}

#[test]
fn the_check_sees_an_import() {
    assert!(names("use crate::http::{self, AppState};", "http"));
    assert!(names("    let x = crate::http::blocking(work);", "http"));
    assert!(names("use crate::{cli, http};", "cli"));
    assert!(names("use crate::{cli, http::AppState};", "http"));
    assert!(names("use crate::http;", "http"));
    assert!(!names("use crate::https_proxy::X;", "http"));
    assert!(!names("// see crate::http::guard", "http"));
}
