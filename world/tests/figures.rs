//! `tether-world figures`: the table covers every figure the docs show and no other, a
//! figure made by `figures` is the one its command makes by hand, `--into` replaces only an
//! SVG tether wrote, and bad names and folders are refused cleanly.

use clap::Parser;
use std::collections::BTreeSet;
use std::path::Path;
use tether_tests::{
    assert_no_panic, assert_one_line_failure, describe, s, stderr, workspace_root, TempRun,
    WorldCmd,
};
use tether_world::cli::Cli;
use tether_world::study::figures::{FIGURES, SOURCES};

/// The stems of the images `page` (a markdown file) shows from the `figures/` folder.
fn images_of(page: &Path) -> BTreeSet<String> {
    let text = std::fs::read_to_string(page).unwrap_or_else(|e| panic!("{}: {e}", page.display()));
    let mut found = BTreeSet::new();
    for (i, _) in text.match_indices("](") {
        // an image: `![` earlier on the same line
        if text[..i]
            .rfind("![")
            .is_none_or(|b| text[b..i].contains('\n'))
        {
            continue;
        }
        let link = &text[i + 2..];
        let link = &link[..link.find(')').unwrap_or(link.len())];
        let name = link.rsplit_once("figures/").map(|(_, n)| n);
        if let Some(stem) = name.and_then(|n| n.strip_suffix(".svg")) {
            found.insert(stem.to_string());
        }
    }
    found
}

/// Every markdown file under `dir`.
fn markdown_under(dir: &Path, out: &mut Vec<std::path::PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap().map(Result::unwrap) {
        let p = e.path();
        if p.is_dir() {
            markdown_under(&p, out);
        } else if p.extension().is_some_and(|x| x == "md") {
            out.push(p);
        }
    }
}

#[test]
fn the_table_covers_exactly_the_figures_of_the_docs() {
    let docs = workspace_root().join("docs");
    let table: BTreeSet<String> = FIGURES.iter().map(|f| f.name.to_string()).collect();
    assert_eq!(table.len(), FIGURES.len(), "a figure named twice");
    let results = images_of(&docs.join("results.md"));
    assert!(results.len() >= 20, "the results page shows {results:?}");
    let missing: Vec<&String> = results.difference(&table).collect();
    assert!(
        missing.is_empty(),
        "docs/results.md shows figures no source makes: {missing:?}"
    );
    let files: BTreeSet<String> = std::fs::read_dir(docs.join("figures"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "svg"))
        .map(|p| p.file_stem().unwrap().to_string_lossy().into_owned())
        .collect();
    assert_eq!(files, table, "docs/figures/ against the table of `figures`");
    let mut pages = Vec::new();
    markdown_under(&docs, &mut pages);
    let shown: BTreeSet<String> = pages.iter().flat_map(|p| images_of(p)).collect();
    assert_eq!(shown, table, "the figures the docs show against the table");
    for f in FIGURES {
        assert!(
            SOURCES.iter().any(|s| s.name == f.source),
            "{}: no source",
            f.name
        );
    }
}

#[test]
fn a_figure_is_the_one_its_command_makes() {
    let t = TempRun::new("figures");
    let (out, into) = (t.join("out"), t.join("into"));
    std::fs::create_dir_all(&into).unwrap();
    // an SVG tether wrote is replaced
    let old = into.join("initial-fig3-13.svg");
    WorldCmd::draw("fig3-12").out(&old).cwd(t.dir()).succeeds();
    let o = WorldCmd::new(["figures", "--only", "fig3-13-snapshots,initial-fig3-13"])
        .out(&out)
        .arg("--into")
        .arg(&into)
        .cwd(t.dir())
        .output();
    assert_eq!(o.status.code(), Some(0), "{}", describe(&o));
    assert_no_panic(&stderr(&o), "figures");

    let direct = t.join("direct");
    WorldCmd::run("fig3-13")
        .out(&direct)
        .force()
        .quiet()
        .cwd(t.dir())
        .succeeds();
    let drawn = t.join("initial.svg");
    WorldCmd::draw("fig3-13")
        .out(&drawn)
        .cwd(t.dir())
        .succeeds();
    for (name, by_hand) in [
        ("fig3-13-snapshots", direct.join("snapshots.svg")),
        ("initial-fig3-13", drawn),
    ] {
        let want = std::fs::read(&by_hand).unwrap();
        let text = String::from_utf8_lossy(&want);
        assert!(tether_world::plot::marked(&text), "{name}: tether's marker");
        for dir in [out.join("figures"), into.clone()] {
            let got = std::fs::read(dir.join(format!("{name}.svg"))).unwrap();
            assert!(
                got == want,
                "{name} in {} differs from {}",
                dir.display(),
                by_hand.display()
            );
        }
    }
    // only what was asked for, from its own source folders
    let made: BTreeSet<String> = std::fs::read_dir(out.join("figures"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(
        made,
        ["fig3-13-snapshots.svg", "initial-fig3-13.svg"]
            .map(String::from)
            .into()
    );
    assert!(out.join("fig3-13").join("summary.json").exists());
    assert!(!out.join("fig3-14").exists());
}

#[test]
fn into_refuses_a_file_tether_did_not_write() {
    let t = TempRun::new("figures-into");
    let into = t.join("docs");
    std::fs::create_dir_all(&into).unwrap();
    let theirs = into.join("initial-fig3-12.svg");
    let content = b"<svg xmlns=\"http://www.w3.org/2000/svg\">someone's own</svg>\n";
    std::fs::write(&theirs, content).unwrap();
    let o = WorldCmd::new(["figures", "--only", "initial-fig3-12"])
        .out(t.join("out"))
        .arg("--into")
        .arg(&into)
        .cwd(t.dir())
        .output();
    let line = assert_one_line_failure(&o, "figures --into over a file of someone else");
    assert!(line.contains(s(&theirs)), "names the file: {line}");
    assert_eq!(std::fs::read(&theirs).unwrap(), content, "left untouched");
    assert_eq!(std::fs::read_dir(&into).unwrap().count(), 1);
}

#[test]
fn unknown_names_and_bad_folders_are_refused() {
    let t = TempRun::new("figures-bad");
    let out = t.join("out");
    for flag in ["--list", "--out"] {
        let mut cmd = WorldCmd::new(["figures", "--only", "fig3-13-snapshots,no-such-figure"]);
        cmd = if flag == "--out" {
            cmd.out(&out)
        } else {
            cmd.arg(flag)
        };
        let o = cmd.cwd(t.dir()).output();
        let line = assert_one_line_failure(&o, &format!("figures {flag} --only no-such-figure"));
        assert!(line.contains("\"no-such-figure\""), "names it: {line}");
    }
    assert!(!out.exists(), "nothing made for a refused name");
    let blocker = t.join("blocker");
    std::fs::write(&blocker, "a file\n").unwrap();
    let o = WorldCmd::new(["figures", "--only", "initial-fig3-12"])
        .out(blocker.join("x"))
        .cwd(t.dir())
        .output();
    let line = assert_one_line_failure(&o, "figures --out under a file");
    assert!(line.contains(s(&blocker)), "names the folder: {line}");
    assert_eq!(std::fs::read(&blocker).unwrap(), b"a file\n");
}

#[test]
fn list_prints_every_figure_with_its_command_and_cost() {
    let o = WorldCmd::new(["figures", "--list"])
        .cwd(workspace_root())
        .succeeds();
    let text = String::from_utf8_lossy(&o.stdout).into_owned();
    for f in FIGURES {
        let line = text
            .lines()
            .find(|l| l.split_whitespace().next() == Some(f.name))
            .unwrap_or_else(|| panic!("--list: no line for {}:\n{text}", f.name));
        assert!(line.contains("tether-world "), "{line}");
        assert!(
            line.contains(" s ") || line.contains(" cases "),
            "a cost: {line}"
        );
    }
    assert!(
        text.contains("tether-world run fig3-13 --out DIR/fig3-13 --force"),
        "{text}"
    );
    assert!(
        text.contains("1800 cases"),
        "the thesis sweep's size:\n{text}"
    );
    assert!(
        text.contains("--set 'params.los_margin=\"min\"'"),
        "a word quoted for the shell:\n{text}"
    );
}

#[test]
fn every_source_is_a_command_line_tether_world_takes() {
    for s in SOURCES {
        assert!(s.figures().next().is_some(), "{} makes no figure", s.name);
        for line in s.commands(&Path::new("out").join(s.name)) {
            let argv = std::iter::once("tether-world".into()).chain(line.clone());
            let parsed = Cli::try_parse_from::<_, std::ffi::OsString>(argv);
            assert!(parsed.is_ok(), "{}: {line:?}: {:?}", s.name, parsed.err());
        }
    }
}
