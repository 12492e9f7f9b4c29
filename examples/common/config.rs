//! `--config FILE` for the examples: the scenario from a TOML or JSON file
//! (by its extension), the paper's (`PaperScenario::paper`) without one.
//! The file is checked as the library checks code: a refused value names
//! its parameter (see `docs/bad-input.md`).

use std::path::Path;

use hitl_sim::{LawKind, PaperScenario};

/// The scenario of a file (the law and the feedback are each run's
/// choice: set them on the result).
pub fn load(path: &Path) -> Result<PaperScenario<f64>, String> {
    let at = |e: &dyn core::fmt::Display| format!("{}: {e}", path.display());
    let text = std::fs::read_to_string(path).map_err(|e| at(&e))?;
    match path.extension().and_then(|e| e.to_str()) {
        Some("toml") => toml::from_str(&text).map_err(|e| at(&e)),
        Some("json") => serde_json::from_str(&text).map_err(|e| at(&e)),
        _ => Err(at(&"expected a .toml or .json file")),
    }
}

/// `--config FILE` taken out of the command-line arguments (the program
/// name first): the scenario of the file, or the paper's without one, and
/// the arguments left. A bad file ends the program with its error.
pub fn from_args() -> (PaperScenario<f64>, Vec<String>) {
    let mut args: Vec<String> = std::env::args().collect();
    let Some(at) = args.iter().position(|a| a == "--config") else {
        return (PaperScenario::paper(LawKind::Modified, false), args);
    };
    let scenario = match args.get(at + 1).ok_or("--config needs a file".to_string()) {
        Ok(path) => load(Path::new(path)),
        Err(e) => Err(e),
    };
    match scenario {
        Ok(s) => {
            args.drain(at..at + 2);
            (s, args)
        }
        Err(e) => {
            eprintln!("{e}");
            std::process::exit(2);
        }
    }
}
