//! `tether-world figures`: the figures of the results page, each made by the tether-world
//! command its source names in [`crate::study::figures`], parsed and dispatched as that
//! command line would be; then gathered into `DIR/figures/` and, with `--into`, copied on.

use super::Cli;
use crate::study::figures::{self, Cost, Figure, Source};
use clap::Parser;
use std::ffi::{OsStr, OsString};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The flags of `tether-world figures`.
#[derive(Debug, clap::Args)]
pub struct FiguresArgs {
    /// The folder to make: each source's output in `DIR/<source>/` (a run folder, a sweep's
    /// results, a drawing), every figure made in `DIR/figures/<name>.svg`.
    #[arg(long, short, value_name = "DIR", required_unless_present = "list")]
    pub out: Option<PathBuf>,
    /// Only these figures (comma-separated names: the file stems of docs/figures, e.g.
    /// `fig3-13-snapshots`); a source that makes several runs once. Default: all.
    #[arg(long, value_name = "NAMES", value_delimiter = ',')]
    pub only: Vec<String>,
    /// Also copy every figure made into this folder (e.g. docs/figures). A file there is
    /// replaced only if it is an SVG tether wrote; any other is refused before anything runs.
    #[arg(long, value_name = "DIR")]
    pub into: Option<PathBuf>,
    /// Print each figure with the command line that makes it and its rough cost (seconds,
    /// or a sweep's case count), and exit.
    #[arg(long)]
    pub list: bool,
}

/// `tether-world figures`: 0 when every figure asked for was made; otherwise the error
/// names the figures not made (those made are kept and printed).
pub(super) fn figures(args: &FiguresArgs) -> Result<i32, String> {
    let (chosen, sources) = figures::select(&args.only).map_err(|e| e.to_string())?;
    let Some(out) = args.out.as_deref().filter(|_| !args.list) else {
        list(&chosen, &sources, args.out.as_deref());
        return Ok(0);
    };
    let gathered = out.join("figures");
    let mut targets = vec![gathered.as_path()];
    targets.extend(args.into.as_deref());
    for (flag, dir) in ["--out", "--into"].iter().zip(&targets) {
        std::fs::create_dir_all(dir)
            .map_err(|e| format!("figures {flag}: cannot create {}: {e}", dir.display()))?;
    }
    // every file to be replaced is checked before anything runs
    for f in &chosen {
        for dir in &targets {
            figures::may_replace(&svg(dir, f)).map_err(|e| e.to_string())?;
        }
    }
    let mut made = Vec::new();
    let mut failed: Vec<(&Figure, String)> = Vec::new();
    for s in &sources {
        let mine = chosen.iter().filter(|f| f.source == s.name);
        let dir = out.join(s.name);
        if let Err(e) = make(s, &dir) {
            failed.extend(mine.map(|f| (*f, e.clone())));
            continue;
        }
        for f in mine {
            let placed = targets
                .iter()
                .try_for_each(|t| figures::place(&dir.join(f.file), &svg(t, f)));
            match placed {
                Ok(()) => made.push(*f),
                Err(e) => failed.push((*f, e.to_string())),
            }
        }
    }
    report(&made, &failed, &targets)
}

/// Where figure `f` goes in `dir`.
fn svg(dir: &Path, f: &Figure) -> PathBuf {
    dir.join(format!("{}.svg", f.name))
}

/// Runs the commands of `s` into `dir`, as `tether-world` runs them; the first failure in
/// one line.
fn make(s: &Source, dir: &Path) -> Result<(), String> {
    std::fs::create_dir_all(dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    let start = Instant::now();
    for line in s.commands(dir) {
        let shown = shell_line(&line);
        outln!("figures: {shown}");
        let argv = std::iter::once(OsString::from("tether-world")).chain(line);
        let cli = Cli::try_parse_from(argv).map_err(|e| format!("`{shown}`: {}", e.kind()))?;
        match super::dispatch(cli.command) {
            Ok(0) => {}
            Ok(code) => return Err(format!("`{shown}` ended with exit code {code}")),
            Err(e) => return Err(format!("`{shown}`: {e}")),
        }
    }
    outln!(
        "figures: {} made in {:.1} s",
        s.name,
        start.elapsed().as_secs_f64()
    );
    Ok(())
}

/// The closing lines: each figure made, then those not made and why (an error).
fn report(
    made: &[&Figure],
    failed: &[(&Figure, String)],
    targets: &[&Path],
) -> Result<i32, String> {
    for f in made {
        let paths: Vec<String> = targets
            .iter()
            .map(|t| svg(t, f).display().to_string())
            .collect();
        outln!("{}", paths.join(" "));
    }
    if failed.is_empty() {
        outln!("figures: {} made", made.len());
        return Ok(0);
    }
    for (f, why) in failed {
        eprintln!("tether-world: figure {} not made: {why}", f.name);
    }
    let names: Vec<&str> = failed.iter().map(|(f, _)| f.name).collect();
    Err(format!(
        "figures: {} made, {} not made ({})",
        made.len(),
        failed.len(),
        names.join(", ")
    ))
}

/// `figures --list`: a line per figure (its name, the rough cost of its source and the
/// command lines that make it, into `out` or `DIR`), and the sum.
fn list(chosen: &[&Figure], sources: &[&Source], out: Option<&Path>) {
    let out = out.unwrap_or(Path::new("DIR"));
    let (mut seconds, mut cases) = (0, 0);
    for s in sources {
        let cost = match s.cost() {
            Ok(Cost::Seconds(n)) => {
                seconds += n;
                format!("about {n} s")
            }
            Ok(Cost::Cases(n)) => {
                cases += n;
                format!("{n} cases")
            }
            Err(e) => format!("cases unknown ({e})"),
        };
        let lines: Vec<String> = s
            .commands(&out.join(s.name))
            .iter()
            .map(|l| shell_line(l))
            .collect();
        for f in chosen.iter().filter(|f| f.source == s.name) {
            outln!("{:<28} {:<12} {}", f.name, cost, lines.join(" && "));
        }
    }
    outln!(
        "{} figures from {} sources: runs and drawings about {seconds} s, sweeps {cases} cases (about a second each on 2 cores)",
        chosen.len(),
        sources.len()
    );
}

/// A command line as a shell would take it: `tether-world` and each word, quoted if need be.
fn shell_line(line: &[OsString]) -> String {
    std::iter::once("tether-world".to_string())
        .chain(line.iter().map(|w| shell_word(w)))
        .collect::<Vec<_>>()
        .join(" ")
}

fn shell_word(w: &OsStr) -> String {
    let s = w.to_string_lossy();
    let plain = |c: char| c.is_ascii_alphanumeric() || "-_./=,:+@%".contains(c);
    if !s.is_empty() && s.chars().all(plain) {
        s.into_owned()
    } else {
        format!("'{}'", s.replace('\'', r"'\''"))
    }
}
