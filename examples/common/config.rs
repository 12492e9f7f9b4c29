//! `--config FILE` for the examples: the scenario from a TOML or JSON file
//! (by its extension), the paper's (`PaperScenario::paper`) without one.
//! The file is checked as the library checks code: a refused value names
//! its parameter (see `docs/bad-input.md`).

use std::error::Error;
use std::path::Path;

use hitl_sim::{LawKind, PaperScenario};

/// The scenario of a file, for `law` with or without `feedback` (a run's
/// choices, not the file's).
pub fn load(
    path: &Path,
    law: LawKind,
    feedback: bool,
) -> Result<PaperScenario<f64>, Box<dyn Error>> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let file: PaperScenario<f64> = match path.extension().and_then(|e| e.to_str()) {
        Some("toml") => toml::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))?,
        Some("json") => {
            serde_json::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))?
        }
        _ => return Err(format!("{}: expected a .toml or .json file", path.display()).into()),
    };
    Ok(PaperScenario {
        law,
        feedback,
        ..file
    })
}

/// `--config FILE` taken out of the command-line arguments (the program
/// name first), and the arguments left.
pub fn take_config(mut args: Vec<String>) -> Result<(Option<String>, Vec<String>), Box<dyn Error>> {
    let Some(at) = args.iter().position(|a| a == "--config") else {
        return Ok((None, args));
    };
    if at + 1 >= args.len() {
        return Err("--config needs a file".into());
    }
    let file = args.remove(at + 1);
    args.remove(at);
    Ok((Some(file), args))
}

/// The scenario of `--config FILE` if given, else the paper's.
pub fn scenario(
    config: Option<&str>,
    law: LawKind,
    feedback: bool,
) -> Result<PaperScenario<f64>, Box<dyn Error>> {
    match config {
        Some(path) => load(Path::new(path), law, feedback),
        None => Ok(PaperScenario::paper(law, feedback)),
    }
}
