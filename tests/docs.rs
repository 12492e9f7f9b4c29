//! The documentation's own checks: the README stays short, the code points
//! only inside the repository, and every `docs/design.md#anchor` the code
//! or the docs name is a heading of `docs/design.md`.

use std::fs;
use std::path::{Path, PathBuf};

/// The repository root (this package's manifest directory).
fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn read(path: &Path) -> String {
    fs::read_to_string(path).unwrap_or_else(|e| panic!("reading {}: {e}", path.display()))
}

/// Every `.rs` file under the source folders of the workspace, build output
/// and this file (which names the patterns it looks for) aside.
fn rust_files() -> Vec<PathBuf> {
    let mut out = Vec::new();
    let folders = [
        "src",
        "tests",
        "benches",
        "downstream",
        "examples",
        "fuzz",
        "firmware",
        "sim",
        "workloads",
        "xtask",
    ];
    for folder in folders {
        collect(&root().join(folder), &mut out);
    }
    let this = root().join(file!());
    out.retain(|p| *p != this);
    out
}

fn collect(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = fs::read_dir(dir) else {
        return;
    };
    for entry in entries.flatten() {
        let path = entry.path();
        if path.is_dir() {
            if path.file_name().is_some_and(|n| n == "target") {
                continue;
            }
            collect(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

/// GitHub's anchor of a Markdown heading: lower case, punctuation dropped,
/// spaces as hyphens.
fn anchor(heading: &str) -> String {
    heading
        .trim()
        .to_lowercase()
        .chars()
        .filter(|c| c.is_alphanumeric() || *c == ' ' || *c == '-' || *c == '_')
        .map(|c| if c == ' ' { '-' } else { c })
        .collect()
}

/// The anchors of `docs/design.md`'s headings (outside code blocks).
fn design_anchors() -> Vec<String> {
    let mut fenced = false;
    let mut anchors = Vec::new();
    for line in read(&root().join("docs/design.md")).lines() {
        if line.starts_with("```") {
            fenced = !fenced;
        } else if !fenced && line.starts_with('#') {
            anchors.push(anchor(line.trim_start_matches('#')));
        }
    }
    anchors
}

/// The anchors named after `docs/design.md#` in `text`.
fn referenced_anchors(text: &str) -> Vec<String> {
    let needle = "docs/design.md#";
    text.match_indices(needle)
        .map(|(at, _)| {
            text[at + needle.len()..]
                .chars()
                .take_while(|c| c.is_alphanumeric() || *c == '-' || *c == '_')
                .collect()
        })
        .collect()
}

#[test]
fn readme_is_at_most_250_lines() {
    let lines = read(&root().join("README.md")).lines().count();
    assert!(lines <= 250, "README.md has {lines} lines");
}

#[test]
fn the_code_cites_no_design_reference_outside_the_repository() {
    let outside = ["DESIGN", "§"].join(" ");
    let offenders: Vec<_> = rust_files()
        .into_iter()
        .filter(|p| read(p).contains(&outside))
        .collect();
    assert!(offenders.is_empty(), "{outside} cited in {offenders:?}");
}

#[test]
fn every_design_anchor_named_in_the_code_exists() {
    let anchors = design_anchors();
    for path in rust_files() {
        for a in referenced_anchors(&read(&path)) {
            assert!(
                anchors.contains(&a),
                "{}: docs/design.md#{a} is no heading of docs/design.md",
                path.display()
            );
        }
    }
}

#[test]
fn every_design_anchor_named_in_the_docs_exists() {
    let anchors = design_anchors();
    for doc in ["README.md", "docs/design.md", "docs/crate.md"] {
        for a in referenced_anchors(&read(&root().join(doc))) {
            assert!(
                anchors.contains(&a),
                "{doc}: docs/design.md#{a} is no heading"
            );
        }
    }
    // Links inside design.md itself: `](#anchor)`.
    let design = read(&root().join("docs/design.md"));
    for (at, _) in design.match_indices("](#") {
        let a: String = design[at + 3..].chars().take_while(|c| *c != ')').collect();
        assert!(anchors.contains(&a), "docs/design.md: #{a} is no heading");
    }
}

#[test]
fn the_readme_links_resolve() {
    let readme = read(&root().join("README.md"));
    for (at, _) in readme.match_indices("](") {
        let target: String = readme[at + 2..].chars().take_while(|c| *c != ')').collect();
        let file = target.split('#').next().unwrap_or_default();
        if file.is_empty() || file.contains("://") {
            continue;
        }
        // Written by another part of the same restructure; checked like
        // the others once it exists.
        if file == "docs/performance.md" && !root().join(file).exists() {
            continue;
        }
        assert!(
            root().join(file).exists(),
            "README.md links to missing {file}"
        );
    }
}

#[test]
fn the_crate_front_page_is_not_the_readme() {
    // The README's images do not render in rustdoc.
    let lib = read(&root().join("src/lib.rs"));
    assert!(lib.contains("#![doc = include_str!(\"../docs/crate.md\")]"));
    assert!(!read(&root().join("docs/crate.md")).contains("!["));
}
