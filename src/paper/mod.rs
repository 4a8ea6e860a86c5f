//! The paper, regenerated: `patrol paper --out docs/paper` computes the
//! paper's case studies with `patrol-core` and writes its Figures 1, 2, 6, 7,
//! 9, 11 and 12 as SVG, the numbers the paper quotes beside ours as
//! `numbers.json`, and a `README.md` that sets the two side by side.
//!
//! Everything here is deterministic: the same build writes the same bytes,
//! so the committed files can be checked against a fresh run
//! (`tests/paper.rs`). No numerics live here beyond arranging the core's
//! results for plotting and counting.

mod cases;
mod figures;
mod numbers;
mod readme;

use std::path::Path;

pub use numbers::Numbers;

/// Why the paper could not be regenerated: which step failed, and the core's
/// reason.
#[derive(Debug, thiserror::Error)]
#[error("{step}: {source}")]
pub struct PaperError {
    step: &'static str,
    #[source]
    source: Box<dyn std::error::Error + Send + Sync>,
}

impl PaperError {
    fn new(
        step: &'static str,
        source: impl Into<Box<dyn std::error::Error + Send + Sync>>,
    ) -> Self {
        Self {
            step,
            source: source.into(),
        }
    }
}

/// Attaches the failing step to a core error.
trait At<T> {
    fn at(self, step: &'static str) -> Result<T, PaperError>;
}

impl<T, E: std::error::Error + Send + Sync + 'static> At<T> for Result<T, E> {
    fn at(self, step: &'static str) -> Result<T, PaperError> {
        self.map_err(|e| PaperError::new(step, e))
    }
}

/// One generated file.
#[derive(Debug, Clone, PartialEq)]
pub struct File {
    /// Its name inside the output folder.
    pub name: &'static str,
    /// Its bytes.
    pub body: Vec<u8>,
}

/// The regenerated paper: its figures, its numbers and the README.
#[derive(Debug, Clone)]
pub struct Paper {
    /// The numbers, ours and the paper's.
    pub numbers: Numbers,
    /// Every file, in the order written: the figures, `numbers.json`,
    /// `README.md`.
    pub files: Vec<File>,
}

/// Computes every case study and renders every file.
///
/// # Errors
/// [`PaperError`] naming the step whose computation failed (which would be a
/// bug: every setting here is fixed and valid).
pub fn build() -> Result<Paper, PaperError> {
    let results = cases::compute()?;
    let mut files = figures::render(&results);
    let numbers = Numbers::from(&results);
    let mut json = serde_json::to_vec_pretty(&numbers).at("serialising the numbers")?;
    json.push(b'\n');
    files.push(File {
        name: "numbers.json",
        body: json,
    });
    let readme = readme::render(&numbers, &files)?;
    files.push(File {
        name: "README.md",
        body: readme.into_bytes(),
    });
    Ok(Paper { numbers, files })
}

impl Paper {
    /// Writes every file into `dir`, creating it if needed.
    ///
    /// # Errors
    /// The I/O error of the first file that could not be written.
    pub fn write(&self, dir: &Path) -> std::io::Result<()> {
        std::fs::create_dir_all(dir)?;
        for file in &self.files {
            std::fs::write(dir.join(file.name), &file.body)?;
        }
        Ok(())
    }
}
