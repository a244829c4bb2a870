//! The benches as markdown tables (what the README shows), written by `tabled` in its
//! markdown style: cells padded to their column's width, numbers right-aligned.

use super::runtime::{RuntimeBench, RuntimeRow};
use super::solver::{SolverBench, SolverRow};
use tabled::builder::Builder;
use tabled::grid::config::Offset;
use tabled::settings::object::{Cell, Columns};
use tabled::settings::style::{LineChar, Style};
use tabled::settings::Alignment;

/// How a column of a markdown table aligns its cells.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Align {
    /// Text.
    Left,
    /// Numbers.
    Right,
}

/// A markdown table: the header of `columns`, their alignment row (`---:` for a column
/// aligned right), then one line per row of `rows` (as many cells as columns).
pub(crate) fn table(
    columns: &[(&str, Align)],
    rows: impl IntoIterator<Item = Vec<String>>,
) -> String {
    let mut builder = Builder::default();
    builder.push_record(columns.iter().map(|(name, _)| *name));
    for row in rows {
        debug_assert_eq!(row.len(), columns.len(), "{row:?}");
        builder.push_record(row);
    }
    let mut t = builder.build();
    t.with(Style::markdown());
    for (i, _) in columns
        .iter()
        .enumerate()
        .filter(|(_, c)| c.1 == Align::Right)
    {
        t.modify(Columns::one(i), Alignment::right());
        // the alignment row is the line above row 1
        t.modify(Cell::new(1, i), LineChar::horizontal(':', Offset::End(0)));
    }
    format!("{t}\n")
}

/// A p50 / p99 pair (µs) as one cell, rounded to the µs.
fn pair(v: [f64; 2]) -> String {
    format!("{:.0} / {:.0}", v[0], v[1])
}

/// The solver bench as a markdown table, after a line naming the floor.
pub fn solver_markdown(b: &SolverBench) -> String {
    use Align::{Left as L, Right as R};
    let f = &b.floor;
    let mut out = format!(
        "Floor (a bare Clarabel solve, setup included, of a fixed SOCP: 4 variables, 8 linear rows, one 3-cone; {} Clarabel iterations): p50 {:.1} µs, p99 {:.1} µs over {} solves.\n\n",
        f.iterations, f.p50_us, f.p99_us, f.repeats
    );
    if b.turns > 1 {
        out.push_str(&format!(
            "The medians of {} turns (each the floor, then every row), each ratio the median of the turns' ratios; p99 / floor with the turns' range.\n\n",
            b.turns
        ));
    }
    let tail = |r: &SolverRow| match r.p99_floor_ratio_range {
        [low, high] if b.turns > 1 => format!("{:.1} ({low:.1}-{high:.1})", r.p99_floor_ratio),
        _ => format!("{:.1}", r.p99_floor_ratio),
    };
    let columns = [
        ("preset", L),
        ("update", L),
        ("outcome", L),
        ("steps", R),
        ("solves", R),
        ("solve p50 (µs)", R),
        ("p50 / floor", R),
        ("p90", R),
        ("p99", R),
        ("p99 / floor", R),
        ("max", R),
        ("SCP it. p50", R),
        ("Clarabel it. p50", R),
        ("steps/s", R),
    ];
    out.push_str(&table(
        &columns,
        b.rows.iter().map(|r| {
            vec![
                r.preset.clone(),
                r.update.to_string(),
                r.outcome.to_string(),
                r.steps.to_string(),
                r.solves.to_string(),
                format!("{:.0}", r.p50_us),
                format!("{:.1}", r.floor_ratio),
                format!("{:.0}", r.p90_us),
                format!("{:.0}", r.p99_us),
                tail(r),
                format!("{:.0}", r.max_us),
                r.scp_p50.to_string(),
                r.ipm_p50.to_string(),
                format!("{:.0}", r.steps_per_s),
            ]
        }),
    ));
    out
}

/// The runtime bench as markdown: what was measured and how, the table of its rows, the
/// processes flock against the in-process sequential engine, and the rows over Zenoh.
pub fn runtime_markdown(b: &RuntimeBench) -> String {
    let mut out = runtime_preamble(b);
    out.push_str(&runtime_table(&b.rows));
    out.push_str(&versus_sequential(b));
    out.push_str(&zenoh_table(&b.rows));
    out
}

/// The paragraph before the runtime table: the floors and what each column measures.
fn runtime_preamble(b: &RuntimeBench) -> String {
    format!(
        "Floor (bare iceoryx2 ping-pong between two processes, pub-sub + event), before the rows: round trip p50 {:.1} µs, p99 {:.1} µs. Zenoh floor (the same over loopback TCP, sync API): p50 {:.1} µs, p99 {:.1} µs ({:.1}x iceoryx2's p50). Each turn of a row measures the floor again right before its processes run, and holds its ratios against that floor (`floor p50`: the turns' median). {} steps per `open-wide` run; a named scenario runs to its end unless `--steps` caps it. The IPC overhead is the step less the agents' own work (the slowest agent's receive-to-publish, or their sum in sequence); `in-process, the same` takes the in-process engine's step the same way, where no message passes: the world's own work, and the agents' wait for a core when they outnumber the cores. {}\n\n",
        b.floor_rtt_us[0],
        b.floor_rtt_us[1],
        b.zenoh_floor_rtt_us[0],
        b.zenoh_floor_rtt_us[1],
        b.zenoh_floor_rtt_us[0] / b.floor_rtt_us[0].max(1e-9),
        b.steps,
        if b.repeat > 1 {
            format!(
                "Each row: the medians of {} turns (in-process, then processes, one right after the other); each ratio the median of the turns' ratios.",
                b.repeat
            )
        } else {
            String::new()
        }
    )
}

/// The runtime rows: in-process against processes over iceoryx2.
fn runtime_table(rows: &[RuntimeRow]) -> String {
    use Align::{Left as L, Right as R};
    let columns = [
        ("scenario", L),
        ("N", R),
        ("update", L),
        ("steps", R),
        ("outcome", L),
        ("steps/s in-process", R),
        ("steps/s processes", R),
        ("step p50/p99 in-process (µs)", R),
        ("step p50/p99 processes (µs)", R),
        ("IPC overhead p50/p99 (µs)", R),
        ("of which world's own work p50/p99 (µs)", R),
        ("processes / in-process", R),
        ("floor p50 (µs)", R),
        ("overhead / floor", R),
        ("in-process, the same / floor", R),
        ("(processes - in-process) / floor", R),
    ];
    table(
        &columns,
        rows.iter().map(|r| {
            vec![
                r.scenario.clone(),
                r.agents.to_string(),
                r.update.to_string(),
                r.steps.to_string(),
                r.outcome.to_string(),
                format!("{:.0}", r.inprocess_steps_per_s),
                format!("{:.0}", r.processes_steps_per_s),
                pair(r.inprocess_step_us),
                pair(r.processes_step_us),
                pair(r.overhead_us),
                pair(r.world_us),
                format!("{:.2}", r.step_ratio),
                format!("{:.1}", r.floor_rtt_p50_us),
                format!("{:.1}", r.floor_ratio),
                format!("{:.1}", r.inprocess_floor_ratio),
                format!("{:.1}", r.extra_floor_ratio),
            ]
        }),
    )
}

/// The line of the processes flock (simultaneous) against the in-process sequential
/// engine, per scenario; empty when there is none.
fn versus_sequential(b: &RuntimeBench) -> String {
    if b.versus_sequential.is_empty() {
        return String::new();
    }
    let mut out = String::from(
        "\nThe processes flock (simultaneous) against the in-process sequential engine, steps/s:",
    );
    for v in &b.versus_sequential {
        out.push_str(&format!(
            " {} N = {}: {:.0} / {:.0} = {:.2}x;",
            v.scenario,
            v.agents,
            v.processes_simultaneous_steps_per_s,
            v.inprocess_sequential_steps_per_s,
            v.ratio
        ));
    }
    out.pop();
    out.push_str(".\n");
    out
}

/// The rows that also ran over Zenoh, after a line saying so; empty when none did.
fn zenoh_table(rows: &[RuntimeRow]) -> String {
    use Align::{Left as L, Right as R};
    if rows.iter().all(|r| r.zenoh.is_none()) {
        return String::new();
    }
    let columns = [
        ("scenario", L),
        ("N", R),
        ("update", L),
        ("steps/s over Zenoh", R),
        ("step p50/p99 over Zenoh (µs)", R),
        ("IPC overhead p50/p99 (µs)", R),
        ("Zenoh / iceoryx2 step p50", R),
        ("Zenoh floor p50 (µs)", R),
        ("overhead / Zenoh floor", R),
    ];
    let table = table(
        &columns,
        rows.iter().filter_map(|r| {
            let z = r.zenoh.as_ref()?;
            Some(vec![
                r.scenario.clone(),
                r.agents.to_string(),
                r.update.to_string(),
                format!("{:.0}", z.steps_per_s),
                pair(z.step_us),
                pair(z.overhead_us),
                format!("{:.2}", z.step_ratio),
                format!("{:.1}", z.floor_rtt_p50_us),
                format!("{:.1}", z.floor_ratio),
            ])
        }),
    );
    format!("\nOver Zenoh (processes, every agent over loopback TCP):\n\n{table}")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::study::bench::runtime::{RuntimeRow, VersusSequential, ZenohRow};
    use crate::study::bench::solver::SolverRow;
    use crate::study::scaling::{scaling_markdown, ScalingRow};
    use crate::study::solver_floor::SolverFloor;

    fn runtime_row(update: &'static str, zenoh: bool) -> RuntimeRow {
        RuntimeRow {
            scenario: "open-wide".into(),
            agents: 5,
            steps: 100,
            outcome: "timeout",
            update,
            inprocess_steps_per_s: 3429.4,
            processes_steps_per_s: 1949.6,
            inprocess_step_us: [231.2, 992.7],
            processes_step_us: [446.5, 1226.1],
            overhead_us: [316.4, 674.9],
            world_us: [29.3, 50.8],
            step_ratio: 1.914,
            floor_rtt_p50_us: 39.12,
            floor_ratio: 7.06,
            inprocess_overhead_us: [190.3, 801.2],
            inprocess_floor_ratio: 4.86,
            extra_floor_ratio: 4.84,
            turns: Vec::new(),
            zenoh: zenoh.then_some(ZenohRow {
                steps_per_s: 349.2,
                step_us: [1986.4, 7457.3],
                overhead_us: [1838.6, 7305.1],
                step_ratio: 4.384,
                floor_rtt_p50_us: 246.53,
                floor_ratio: 8.31,
            }),
        }
    }

    /// The cells of a markdown table's line, trimmed (`None` for a line outside a table).
    fn cells(line: &str) -> Option<Vec<&str>> {
        let inner = line.strip_prefix('|')?.strip_suffix('|')?;
        Some(inner.split('|').map(str::trim).collect())
    }

    /// Every table the benches print: the header, the alignment row and each row have
    /// the same number of cells, and the alignment row is dashes with a colon at the end
    /// of a right-aligned column.
    fn assert_tables_whole(text: &str) {
        let mut width = None;
        let mut row = 0;
        for line in text.lines() {
            let Some(cells) = cells(line) else {
                (width, row) = (None, 0);
                continue;
            };
            assert_eq!(
                *width.get_or_insert(cells.len()),
                cells.len(),
                "{line}\n{text}"
            );
            if row == 1 {
                for c in &cells {
                    let dashes = c.strip_suffix(':').unwrap_or(c);
                    assert!(
                        !dashes.is_empty() && dashes.chars().all(|d| d == '-'),
                        "{line}"
                    );
                }
            }
            row += 1;
        }
    }

    /// Whether `text` has a table line of exactly these cells.
    fn has_row(text: &str, want: &[&str]) -> bool {
        text.lines().filter_map(cells).any(|c| c == want)
    }

    /// The alignment row of the table whose header starts with `first`: `true` for each
    /// right-aligned column.
    fn right_aligned(text: &str, first: &str) -> Vec<bool> {
        let lines: Vec<&str> = text.lines().collect();
        let header = lines
            .iter()
            .position(|l| cells(l).is_some_and(|c| c[0] == first))
            .unwrap_or_else(|| panic!("a table of {first:?}\n{text}"));
        let align = cells(lines[header + 1]).expect("the alignment row");
        align.iter().map(|c| c.ends_with(':')).collect()
    }

    #[test]
    fn the_bench_tables_have_one_cell_per_column_in_every_row() {
        let runtime = RuntimeBench {
            steps: 100,
            repeat: 10,
            floor_rtt_us: [31.5, 57.8],
            zenoh_floor_rtt_us: [159.2, 254.8],
            rows: vec![
                runtime_row("simultaneous", true),
                runtime_row("sequential", false),
            ],
            versus_sequential: vec![VersusSequential {
                scenario: "fig3-13".into(),
                agents: 5,
                processes_simultaneous_steps_per_s: 454.2,
                inprocess_sequential_steps_per_s: 343.9,
                ratio: 1.3207,
            }],
        };
        let solver = SolverBench {
            turns: 1,
            floor: SolverFloor {
                repeats: 2000,
                p50_us: 74.21,
                p99_us: 120.5,
                iterations: 8,
            },
            rows: vec![SolverRow {
                preset: "fig3-13".into(),
                update: "simultaneous",
                outcome: "reached",
                steps: 182,
                solves: 728,
                p50_us: 383.4,
                p90_us: 610.2,
                p99_us: 901.7,
                max_us: 1500.1,
                scp_p50: 2,
                ipm_p50: 11,
                steps_per_s: 498.6,
                floor_ratio: 5.17,
                p99_floor_ratio: 12.15,
                p99_floor_ratio_range: [12.15, 12.15],
            }],
        };
        let scaling = [ScalingRow {
            agents: 1000,
            mode: "inprocess",
            threads: 2,
            steps: 5,
            steps_per_s: 12.94,
            step_us: 77412.8,
            step_us_per_agent: 77.41,
            world_us: 3912.5,
            moving_share: 0.031,
            subproblems: 1.02,
            solve_us_per_agent: 38.4,
            step_per_work: 0.56,
        }];
        let text = [
            runtime_markdown(&runtime),
            solver_markdown(&solver),
            scaling_markdown(&scaling),
        ]
        .join("\n");
        assert_tables_whole(&text);
        // the cells as the README's tables show them
        for row in [
            &[
                "open-wide",
                "5",
                "simultaneous",
                "100",
                "timeout",
                "3429",
                "1950",
                "231 / 993",
                "446 / 1226",
                "316 / 675",
                "29 / 51",
                "1.91",
                "39.1",
                "7.1",
                "4.9",
                "4.8",
            ][..],
            &[
                "open-wide",
                "5",
                "simultaneous",
                "349",
                "1986 / 7457",
                "1839 / 7305",
                "4.38",
                "246.5",
                "8.3",
            ],
            &[
                "fig3-13",
                "simultaneous",
                "reached",
                "182",
                "728",
                "383",
                "5.2",
                "610",
                "902",
                "12.2",
                "1500",
                "2",
                "11",
                "499",
            ],
            &[
                "1000",
                "inprocess",
                "2",
                "5",
                "12.94",
                "77413",
                "77.4",
                "3912",
                "3 %",
                "1.02",
                "38.4",
                "0.56",
            ],
        ] {
            assert!(has_row(&text, row), "{row:?}\n{text}");
        }
        // text left, numbers right
        let (l, r) = (false, true);
        assert_eq!(
            right_aligned(&text, "scenario"),
            [l, r, l, r, l, r, r, r, r, r, r, r, r, r, r, r]
        );
        assert_eq!(
            right_aligned(&text, "preset"),
            [l, l, l, r, r, r, r, r, r, r, r, r, r, r]
        );
        assert_eq!(
            right_aligned(&text, "N"),
            [r, l, r, r, r, r, r, r, r, r, r, r]
        );
        let zenoh = text.split("Over Zenoh").nth(1).expect("the Zenoh table");
        assert_eq!(
            right_aligned(zenoh, "scenario"),
            [l, r, l, r, r, r, r, r, r]
        );
        // in turns: said, and the tail's cell with the turns' range
        let mut turns = solver;
        turns.turns = 10;
        turns.rows[0].p99_floor_ratio_range = [9.04, 16.0];
        let text = solver_markdown(&turns);
        assert!(text.contains("The medians of 10 turns"), "{text}");
        assert!(text.contains("| 12.2 (9.0-16.0) |"), "{text}");
        assert_tables_whole(&text);
    }

    #[test]
    fn a_table_is_its_header_its_alignment_and_a_line_per_row() {
        let columns = [("name", Align::Left), ("n", Align::Right)];
        let rows = [
            vec!["a".to_string(), "1".to_string()],
            vec!["b".into(), "22".into()],
        ];
        // without rows too: the header and the alignment row
        for n in [0, 2] {
            let t = table(&columns, rows[..n].to_vec());
            let lines: Vec<Vec<&str>> = t.lines().map(|l| cells(l).expect(l)).collect();
            assert_eq!(lines.len(), 2 + n, "{t}");
            assert_eq!(lines[0], ["name", "n"]);
            assert!(
                !lines[1][0].contains(':') && lines[1][1].ends_with(':'),
                "{t}"
            );
            for (line, row) in lines[2..].iter().zip(&rows) {
                assert_eq!(line, row, "{t}");
            }
            assert!(t.ends_with("|\n"), "{t:?}");
        }
        // the numbers right-aligned in their column, the text left
        let t = table(&columns, rows);
        assert!(t.contains("| a    |  1 |"), "{t}");
        assert!(t.contains("| b    | 22 |"), "{t}");
    }
}
