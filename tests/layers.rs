//! The code's shape, read from the sources: the top-level modules of every crate form
//! layers (no module imports, through `crate::`, a module that imports it back, however
//! far round), no function outside the tests is longer than 80 lines, and the world
//! returns `String` errors only at its command line's edge.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};
use tether_tests::workspace_root;

/// The crates whose `src/` trees are checked.
const CRATES: [&str; 5] = ["common", "agent", "leader", "world", "python"];

/// Every `.rs` file under `dir` that is not a test module's file.
fn sources(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let Ok(entries) = std::fs::read_dir(dir) else {
        return out;
    };
    for e in entries.flatten() {
        let p = e.path();
        let name = p.file_name().unwrap().to_string_lossy().into_owned();
        if p.is_dir() {
            out.extend(sources(&p));
        } else if name.ends_with(".rs") && name != "tests.rs" && !name.ends_with("_tests.rs") {
            out.push(p);
        }
    }
    out.sort();
    out
}

/// A file's text up to its `#[cfg(test)]` (the tests at its end), without comment lines.
fn code(path: &Path) -> String {
    let text = std::fs::read_to_string(path).unwrap();
    let text = text.split("#[cfg(test)]").next().unwrap_or_default();
    text.lines()
        .filter(|l| !l.trim_start().starts_with("//"))
        .collect::<Vec<_>>()
        .join("\n")
}

/// The top-level module a file of `src` belongs to (`None` for `lib.rs` and `main.rs`).
fn top_module(src: &Path, file: &Path) -> Option<String> {
    let rel = file.strip_prefix(src).unwrap();
    let first = rel
        .components()
        .next()?
        .as_os_str()
        .to_string_lossy()
        .into_owned();
    match first.strip_suffix(".rs") {
        Some("lib" | "main") => None,
        Some(m) => Some(m.to_string()),
        None => Some(first),
    }
}

/// `a -> b` for every `crate::b` path in a file of top-level module `a` of `crate_dir`.
fn imports(crate_dir: &Path) -> BTreeSet<(String, String)> {
    let src = crate_dir.join("src");
    let mut out = BTreeSet::new();
    for file in sources(&src) {
        let Some(a) = top_module(&src, &file) else {
            continue;
        };
        let text = code(&file);
        for (k, _) in text.match_indices("crate::") {
            let rest = &text[k + "crate::".len()..];
            let b: String = rest
                .chars()
                .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
                .collect();
            let before = text[..k].chars().next_back();
            let bounded = before.is_none_or(|c| !(c.is_ascii_alphanumeric() || c == '_'));
            let module = src.join(&b).is_dir() || src.join(format!("{b}.rs")).is_file();
            if bounded && module && b != a {
                out.insert((a.clone(), b));
            }
        }
    }
    out
}

/// The modules that import each other, however far round: each strongly connected set of
/// more than one module.
fn cycles(edges: &BTreeSet<(String, String)>) -> Vec<BTreeSet<String>> {
    let mut next: BTreeMap<&str, Vec<&str>> = BTreeMap::new();
    for (a, b) in edges {
        next.entry(a).or_default().push(b);
    }
    let reach = |from: &str| {
        let (mut seen, mut stack) = (BTreeSet::new(), vec![from]);
        while let Some(x) = stack.pop() {
            if seen.insert(x.to_string()) {
                stack.extend(next.get(x).into_iter().flatten());
            }
        }
        seen
    };
    let modules: BTreeSet<&str> = edges
        .iter()
        .flat_map(|(a, b)| [a.as_str(), b.as_str()])
        .collect();
    let reached: BTreeMap<&str, BTreeSet<String>> =
        modules.iter().map(|&m| (m, reach(m))).collect();
    let mut out: Vec<BTreeSet<String>> = Vec::new();
    for &m in &modules {
        let set: BTreeSet<String> = modules
            .iter()
            .filter(|&&o| reached[m].contains(o) && reached[o].contains(m))
            .map(|o| o.to_string())
            .collect();
        if set.len() > 1 && !out.contains(&set) {
            out.push(set);
        }
    }
    out
}

#[test]
fn the_modules_of_every_crate_form_layers() {
    let root = workspace_root();
    let mut found = Vec::new();
    for krate in CRATES {
        let dir = root.join(krate);
        if !dir.join("src").is_dir() {
            continue;
        }
        let edges = imports(&dir);
        for c in cycles(&edges) {
            let inside: Vec<String> = edges
                .iter()
                .filter(|(a, b)| c.contains(a) && c.contains(b))
                .map(|(a, b)| format!("{a}->{b}"))
                .collect();
            found.push(format!(
                "{krate}: {c:?} import each other: {}",
                inside.join(", ")
            ));
        }
    }
    assert!(found.is_empty(), "module cycles:\n{}", found.join("\n"));
    // the check itself finds a cycle
    let made: BTreeSet<(String, String)> = [("a", "b"), ("b", "c"), ("c", "a"), ("c", "d")]
        .iter()
        .map(|(a, b)| (a.to_string(), b.to_string()))
        .collect();
    assert_eq!(cycles(&made).len(), 1);
    assert_eq!(cycles(&made)[0].len(), 3);
}

/// Every function of `text` (its name, first line from 1, and its length in lines),
/// counted from its `fn` line to its closing brace.
fn functions(text: &str) -> Vec<(String, usize, usize)> {
    let lines: Vec<&str> = text.lines().collect();
    let mut out = Vec::new();
    for (i, line) in lines.iter().enumerate() {
        let t = line.trim_start();
        let Some(at) = t.find("fn ") else { continue };
        let head = &t[..at];
        let is_fn = head.split_whitespace().all(|w| {
            matches!(w, "pub" | "const" | "async" | "unsafe" | "extern" | "\"C\"")
                || w.starts_with("pub(")
        });
        if !is_fn {
            continue;
        }
        let name: String = t[at + 3..]
            .chars()
            .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
            .collect();
        let (mut depth, mut opened) = (0i64, false);
        for (j, l) in lines.iter().enumerate().skip(i) {
            // braces inside strings and char literals do not count
            let mut in_str = false;
            let mut prev = ' ';
            for c in l.split("//").next().unwrap_or_default().chars() {
                match c {
                    '"' if prev != '\\' => in_str = !in_str,
                    '{' if !in_str && prev != '\'' => {
                        depth += 1;
                        opened = true;
                    }
                    '}' if !in_str && prev != '\'' => depth -= 1,
                    _ => {}
                }
                prev = c;
            }
            if !opened && l.contains(';') {
                break;
            }
            if opened && depth == 0 {
                out.push((name.clone(), i + 1, j - i + 1));
                break;
            }
        }
    }
    out
}

#[test]
fn no_function_outside_the_tests_is_over_80_lines() {
    let root = workspace_root();
    let mut long = Vec::new();
    for krate in CRATES {
        for file in sources(&root.join(krate).join("src")) {
            for (name, line, n) in functions(&code_keeping_lines(&file)) {
                if n > 80 {
                    let shown = file.strip_prefix(&root).unwrap().display().to_string();
                    long.push(format!("{shown}:{line} {name}: {n} lines"));
                }
            }
        }
    }
    assert!(
        long.is_empty(),
        "split these by concern:\n{}",
        long.join("\n")
    );
    let made = "fn short() {\n    let s = \"{\";\n}\n\npub(crate) fn long() {\n".to_string()
        + &"    x();\n".repeat(90)
        + "}\n";
    let f = functions(&made);
    assert_eq!(f[0], ("short".into(), 1, 3));
    assert_eq!(f[1], ("long".into(), 5, 92));
}

/// A file's text up to its `#[cfg(test)]`, its lines kept (so that line numbers hold).
fn code_keeping_lines(path: &Path) -> String {
    let text = std::fs::read_to_string(path).unwrap();
    text.split("#[cfg(test)]")
        .next()
        .unwrap_or_default()
        .to_string()
}

#[test]
fn the_world_returns_string_errors_only_at_its_command_line() {
    let root = workspace_root();
    let src = root.join("world/src");
    let mut found = Vec::new();
    for file in sources(&src) {
        if file.starts_with(src.join("cli")) {
            continue;
        }
        for (k, line) in code_keeping_lines(&file).lines().enumerate() {
            let l = line.replace(' ', "");
            if l.contains("Result<") && l.contains(",String>") && l.contains("->") {
                let shown = file.strip_prefix(&root).unwrap().display().to_string();
                found.push(format!("{shown}:{}: {}", k + 1, line.trim()));
            }
        }
    }
    assert!(
        found.is_empty(),
        "one error enum per operation (thiserror), not String:\n{}",
        found.join("\n")
    );
}
