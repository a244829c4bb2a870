//! Fuzzing the scenario parser: mutated preset files and random `--set` overrides load to a
//! scenario or to a one-line error naming the file, never a panic. Seeded trials (the kit's
//! ChaCha8), so a failure names its trial and reruns the same: 500 by default,
//! `TETHER_FUZZ_CASES=20000 cargo test --release -p tether-world --test fuzz_scenario`
//! for more.

use tether_tests::Rng;
use tether_world::scenario::{load_str, parse_override, presets, Source};

/// How many trials each test runs (`TETHER_FUZZ_CASES`, default 500).
fn trials() -> u64 {
    std::env::var("TETHER_FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(500)
}

/// Applies 1 to 5 random edits to `bytes`: overwrite, delete, insert a TOML-ish byte, cut.
fn mutate(bytes: &mut Vec<u8>, rng: &mut Rng) {
    for _ in 0..1 + rng.below(5) {
        if bytes.is_empty() {
            break;
        }
        let i = rng.below(bytes.len());
        let byte = rng.byte();
        match rng.below(4) {
            0 => bytes[i] = byte,
            1 => {
                bytes.remove(i);
            }
            2 => bytes.insert(i, b"-=.[]\"0123456789en\n"[byte as usize % 19]),
            _ => {
                let end = (i + 1 + byte as usize % 40).min(bytes.len());
                bytes.drain(i..end);
            }
        }
    }
}

#[test]
fn mutated_presets_load_or_fail_with_one_line() {
    let all = presets();
    for trial in 0..trials() {
        let mut rng = Rng::seeded(trial);
        let (name, text) = all[rng.below(all.len())];
        let mut bytes = text.as_bytes().to_vec();
        mutate(&mut bytes, &mut rng);
        let text = String::from_utf8_lossy(&bytes).into_owned();
        let label = format!("{name}-mutated.toml");
        if let Err(e) = load_str(&text, &label, name, &[]) {
            let msg = e.to_string();
            assert!(!msg.contains('\n'), "trial {trial}: one line: {msg}");
            assert!(msg.contains(&label), "trial {trial}: names the file: {msg}");
        }
    }
}

#[test]
fn random_overrides_load_or_fail_with_one_line() {
    let keys = [
        "params.d_c",
        "params.d_n",
        "params.agents",
        "params.c1",
        "params.r",
        "params.horizon",
        "corridor.half_width",
        "corridor.turns",
        "corridor.first_length",
        "formation.kind",
        "run.max_steps",
        "goal.radius",
        "leader.target_beyond",
        "seed",
        "nonsense.key",
    ];
    let values = [
        "0",
        "-1",
        "1e308",
        "nan",
        "inf",
        "\"text\"",
        "[]",
        "[[1.0, 2.0], [3.0]]",
        "0.35",
        "3",
        "true",
        "{ angle = 30.0 }",
        "[{ angle = 400.0 }]",
        "1.5",
    ];
    // Every pair once: the product is small enough to be exhaustive.
    for key in keys {
        for value in values {
            let arg = format!("{key}={value}");
            match parse_override(&arg) {
                Err(e) => assert!(!e.to_string().contains('\n'), "{arg}: one line: {e}"),
                Ok(o) => {
                    if let Err(e) = tether_world::scenario::load(&Source::from_arg("fig3-13"), &[o])
                    {
                        let msg = e.to_string();
                        assert!(!msg.contains('\n'), "{arg}: one line: {msg}");
                    }
                }
            }
        }
    }
}
