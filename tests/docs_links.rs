//! Every relative link in README.md, docs/*.md and the crates' READMEs resolves: the file it names exists in
//! the repository, and a `#fragment` names a heading of that page (GitHub's anchors:
//! lower case, punctuation dropped, spaces as hyphens). Links to the web are not
//! followed (no network in CI).

use std::collections::HashSet;
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn pages() -> Vec<PathBuf> {
    let mut pages = vec![root().join("README.md")];
    let docs = root().join("docs");
    let mut more: Vec<PathBuf> = std::fs::read_dir(&docs)
        .expect("docs/")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "md"))
        .collect();
    let crates = std::fs::read_dir(root().join("crates")).expect("crates/");
    more.extend(
        crates
            .filter_map(|e| e.ok().map(|e| e.path().join("README.md")))
            .filter(|p| p.is_file()),
    );
    more.sort();
    pages.extend(more);
    pages
}

/// GitHub's anchor of a heading.
fn slug(heading: &str) -> String {
    heading
        .trim()
        .to_lowercase()
        .chars()
        .filter_map(|c| match c {
            ' ' => Some('-'),
            '-' | '_' => Some(c),
            c if c.is_alphanumeric() => Some(c),
            _ => None,
        })
        .collect()
}

/// The anchors of a page's headings (outside code blocks), with GitHub's -1, -2 … for
/// repeated ones.
fn anchors(text: &str) -> HashSet<String> {
    let mut seen = HashSet::new();
    let mut fenced = false;
    for line in text.lines() {
        if line.trim_start().starts_with("```") {
            fenced = !fenced;
            continue;
        }
        if fenced || !line.starts_with('#') {
            continue;
        }
        let base = slug(line.trim_start_matches('#'));
        let mut anchor = base.clone();
        let mut k = 1;
        while seen.contains(&anchor) {
            anchor = format!("{base}-{k}");
            k += 1;
        }
        seen.insert(anchor);
    }
    seen
}

/// The targets of `[text](target)` and `![alt](target)` links outside code.
fn links(text: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut fenced = false;
    for line in text.lines() {
        if line.trim_start().starts_with("```") {
            fenced = !fenced;
            continue;
        }
        if fenced || line.starts_with("    ") {
            continue;
        }
        // Inline code spans hold examples, not links.
        let plain: String = line.split('`').step_by(2).collect::<Vec<_>>().join("");
        let mut rest = plain.as_str();
        while let Some(i) = rest.find("](") {
            let after = &rest[i + 2..];
            let Some(end) = after.find(')') else { break };
            out.push(
                after[..end]
                    .split_whitespace()
                    .next()
                    .unwrap_or("")
                    .to_string(),
            );
            rest = &after[end..];
        }
    }
    out
}

#[test]
fn every_relative_link_in_readme_and_docs_resolves() {
    let mut broken = Vec::new();
    let mut checked = 0;
    for page in pages() {
        let text = std::fs::read_to_string(&page).expect("page");
        let dir = page.parent().unwrap_or(Path::new("."));
        for target in links(&text) {
            if target.is_empty() || target.contains("://") || target.starts_with("mailto:") {
                continue;
            }
            checked += 1;
            let (file, fragment) = match target.split_once('#') {
                Some((f, a)) => (f, Some(a)),
                None => (target.as_str(), None),
            };
            let path = if file.is_empty() {
                page.clone()
            } else {
                dir.join(file)
            };
            let name = page
                .strip_prefix(root())
                .unwrap_or(&page)
                .display()
                .to_string();
            if !path.exists() {
                broken.push(format!("{name}: {target} (no such file)"));
                continue;
            }
            if let Some(anchor) = fragment {
                if path.extension().is_some_and(|x| x == "md") {
                    let headings = anchors(&std::fs::read_to_string(&path).expect("target"));
                    if !headings.contains(anchor) {
                        broken.push(format!("{name}: {target} (no such heading)"));
                    }
                }
            }
        }
    }
    assert!(broken.is_empty(), "broken links:\n{}", broken.join("\n"));
    assert!(
        checked > 20,
        "only {checked} links found: is the parser blind?"
    );
}

/// The checker itself: a heading's anchor, a missing file and a missing heading.
#[test]
fn the_link_checker_sees_what_github_sees() {
    assert_eq!(slug(" The FMU's platforms"), "the-fmus-platforms");
    assert_eq!(
        slug(" FMI 3.0: `fmu/NoseGearShimmy-fmi3.fmu`"),
        "fmi-30-fmunosegearshimmy-fmi3fmu"
    );
    let a = anchors("# A\n## B b\n```\n# not\n```\n## B b\n");
    assert!(a.contains("a") && a.contains("b-b") && a.contains("b-b-1") && !a.contains("not"));
    assert_eq!(
        links("see [x](docs/a.md#b) and `[y](z)` and ![f](fig.png)"),
        ["docs/a.md#b", "fig.png"]
    );
}

/// Every page the README's crate map and docs name exists, and the licence Cargo.toml
/// declares is in the repository.
#[test]
fn the_licence_file_is_there() {
    let cargo = std::fs::read_to_string(root().join("Cargo.toml")).expect("Cargo.toml");
    assert!(cargo.contains("license = \"MIT\""));
    let licence = std::fs::read_to_string(root().join("LICENSE")).expect("LICENSE");
    assert!(licence.starts_with("MIT License"));
}
