//! The documentation holds together: every relative link of README.md, CHANGELOG.md,
//! CONTRIBUTING.md, ARCHITECTURE.md and `docs/**/*.md` points at a file that exists and,
//! with an anchor, at a heading that file has (GitHub's anchors); the README stays the
//! front door (at most 300 lines, no dated measurement).

use pulldown_cmark::{Event, Parser, Tag, TagEnd};
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use tether_tests::workspace_root;

/// The markdown files the project documents itself in.
fn documents(root: &Path) -> Vec<PathBuf> {
    fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
        for e in std::fs::read_dir(dir).unwrap().flatten() {
            let p = e.path();
            if p.is_dir() {
                walk(&p, out);
            } else if p.extension().is_some_and(|x| x == "md") {
                out.push(p);
            }
        }
    }
    let mut out: Vec<PathBuf> = [
        "README.md",
        "CHANGELOG.md",
        "CONTRIBUTING.md",
        "ARCHITECTURE.md",
    ]
    .iter()
    .map(|f| root.join(f))
    .collect();
    walk(&root.join("docs"), &mut out);
    out.sort();
    out
}

/// GitHub's anchor of a heading's text: lower case, every character but letters, digits,
/// spaces, `-` and `_` dropped, spaces to `-`.
fn slug(text: &str) -> String {
    text.to_lowercase()
        .chars()
        .filter(|c| c.is_alphanumeric() || matches!(c, ' ' | '-' | '_'))
        .map(|c| if c == ' ' { '-' } else { c })
        .collect()
}

/// What one markdown file holds: its headings' anchors (a repeated heading gets `-1`,
/// `-2`, ...) and every link and image target, in order.
fn read(path: &Path) -> (BTreeSet<String>, Vec<String>) {
    let text = std::fs::read_to_string(path).unwrap();
    let (mut anchors, mut links) = (BTreeSet::new(), Vec::new());
    let mut heading: Option<String> = None;
    for event in Parser::new(&text) {
        match event {
            Event::Start(Tag::Heading { .. }) => heading = Some(String::new()),
            Event::Text(t) | Event::Code(t) => {
                if let Some(h) = &mut heading {
                    h.push_str(&t);
                }
            }
            Event::End(TagEnd::Heading(_)) => {
                let base = slug(&heading.take().unwrap_or_default());
                let mut anchor = base.clone();
                let mut k = 0;
                while !anchors.insert(anchor.clone()) {
                    k += 1;
                    anchor = format!("{base}-{k}");
                }
            }
            Event::Start(Tag::Link { dest_url, .. } | Tag::Image { dest_url, .. }) => {
                links.push(dest_url.to_string());
            }
            _ => {}
        }
    }
    (anchors, links)
}

#[test]
fn every_relative_link_and_anchor_of_the_docs_resolves() {
    let root = workspace_root();
    let docs = documents(&root);
    assert!(
        docs.len() > 10,
        "the guide, reference and results pages: {docs:?}"
    );
    let mut broken = Vec::new();
    for doc in &docs {
        let (own, links) = read(doc);
        for link in links {
            if link.contains("://") || link.starts_with("mailto:") {
                continue;
            }
            let (file, anchor) = link.split_once('#').unwrap_or((&link, ""));
            let target = if file.is_empty() {
                doc.clone()
            } else {
                doc.parent().unwrap().join(file)
            };
            let shown = doc.strip_prefix(&root).unwrap().display().to_string();
            if !target.exists() {
                broken.push(format!("{shown}: {link}: no such file"));
                continue;
            }
            if anchor.is_empty() {
                continue;
            }
            let anchors = if file.is_empty() {
                own.clone()
            } else if target.extension().is_some_and(|x| x == "md") {
                read(&target).0
            } else {
                broken.push(format!(
                    "{shown}: {link}: an anchor into a file that is not markdown"
                ));
                continue;
            };
            if !anchors.contains(anchor) {
                broken.push(format!("{shown}: {link}: no heading #{anchor}"));
            }
        }
    }
    assert!(broken.is_empty(), "broken links:\n{}", broken.join("\n"));
}

#[test]
fn the_readme_is_a_front_door() {
    let text = std::fs::read_to_string(workspace_root().join("README.md")).unwrap();
    let lines = text.lines().count();
    assert!(lines <= 300, "README.md is {lines} lines: at most 300");
    // no dated measurement: no date, no time of day
    let dated = text.lines().enumerate().find(|(_, l)| {
        let b = l.as_bytes();
        (0..b.len().saturating_sub(9)).any(|i| {
            b[i..i + 4].iter().all(u8::is_ascii_digit)
                && b[i + 4] == b'-'
                && b[i + 5..i + 7].iter().all(u8::is_ascii_digit)
                && b[i + 7] == b'-'
                && b[i + 8..i + 10].iter().all(u8::is_ascii_digit)
        }) || l.contains(" UTC")
    });
    assert!(
        dated.is_none(),
        "README.md line {}: a dated measurement belongs in CHANGELOG.md or docs/results/runs/: {:?}",
        dated.map_or(0, |d| d.0 + 1),
        dated.map(|d| d.1)
    );
}

#[test]
fn anchors_follow_githubs_rule() {
    assert_eq!(slug("The run folder"), "the-run-folder");
    assert_eq!(slug("`tether-world run`"), "tether-world-run");
    assert_eq!(slug("Outcomes (decisions 6-7)"), "outcomes-decisions-6-7");
    assert_eq!(slug("Table 3.1: average input"), "table-31-average-input");
    assert_eq!(slug("2η = 0.4, u_N"), "2η--04-u_n");
}
