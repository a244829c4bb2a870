//! The value parsers of every number and name the three binaries take on their command
//! lines (`tether-world`, `tether-agent`, `tether-leader`), in one place: each refuses NaN,
//! infinities, negatives and absurd sizes with a one-line error naming the value, before
//! anything is built. Each is a plain `fn(&str) -> Result<T, String>`, so it serves as a
//! clap `value_parser` and can be called by hand.

use crate::run_name::check_run_name;

/// Longest duration any flag in seconds may ask for: one day.
pub const MAX_SECONDS: f64 = 86_400.0;
/// Longest duration any flag in milliseconds may ask for: one hour.
pub const MAX_MILLIS: u64 = 3_600_000;
/// Most steps a count of steps on the command line may ask for.
pub const MAX_STEPS: u64 = 100_000_000;

/// A duration in seconds, finite, above 0 and at most [`MAX_SECONDS`] (`--connect-timeout`).
pub fn seconds(arg: &str) -> Result<f64, String> {
    let v: f64 = arg
        .trim()
        .parse()
        .map_err(|_| format!("{arg:?} is not a number of seconds"))?;
    if !(v.is_finite() && v > 0.0 && v <= MAX_SECONDS) {
        return Err(format!(
            "{arg:?} seconds: give a finite duration above 0 and at most {MAX_SECONDS} s (one day)"
        ));
    }
    Ok(v)
}

/// A duration in whole milliseconds, from 1 to [`MAX_MILLIS`] (`--deadline-ms`, the `MS` of
/// `--stall`).
pub fn millis(arg: &str) -> Result<u64, String> {
    let v: u64 = arg.trim().parse().map_err(|_| {
        format!("{arg:?} is not a whole number of milliseconds (0 to {MAX_MILLIS})")
    })?;
    if !(1..=MAX_MILLIS).contains(&v) {
        return Err(format!(
            "{arg:?} ms: give a duration from 1 to {MAX_MILLIS} ms (one hour)"
        ));
    }
    Ok(v)
}

/// A whole count from `min` to `max`; `what` names it in the error (`steps`, `agents`).
pub fn count(arg: &str, what: &str, min: u64, max: u64) -> Result<u64, String> {
    let v: u64 = arg
        .trim()
        .parse()
        .map_err(|_| format!("{arg:?} is not a whole number of {what}"))?;
    if !(min..=max).contains(&v) {
        return Err(format!("{arg:?} {what}: give {min} to {max}"));
    }
    Ok(v)
}

/// A step number, 0 to [`MAX_STEPS`] (the `STEP` of `--kill ID@STEP`).
pub fn step(arg: &str) -> Result<u64, String> {
    count(arg, "steps", 0, MAX_STEPS)
}

/// A probability, finite and in [0, 1] (the `RATE` of `--chaos SEED:RATE`).
pub fn rate(arg: &str) -> Result<f64, String> {
    let v: f64 = arg
        .trim()
        .parse()
        .map_err(|_| format!("{arg:?} is not a number"))?;
    if !(0.0..=1.0).contains(&v) {
        return Err(format!("{arg:?} is not a probability in [0, 1]"));
    }
    Ok(v)
}

/// A run name (`--run`), by the one rule of [`check_run_name`]: 1-32 characters out of
/// A-Z a-z 0-9 `-`, not starting with `-` (it would be read as a flag).
pub fn run_name(arg: &str) -> Result<String, String> {
    check_run_name(arg).map_err(|e| e.to_string())?;
    Ok(arg.to_string())
}

/// A Zenoh endpoint of the world (`--listen`, `--connect`): `tcp/HOST:PORT` or
/// `tls/HOST:PORT`, as Zenoh parses it.
pub fn endpoint(arg: &str) -> Result<String, String> {
    if !(arg.starts_with("tcp/") || arg.starts_with("tls/")) {
        return Err(format!(
            "{arg:?}: give a Zenoh endpoint tcp/HOST:PORT or tls/HOST:PORT"
        ));
    }
    zenoh::config::EndPoint::try_from(arg.to_string())
        .map_err(|e| format!("{arg:?} is not a Zenoh endpoint: {e}"))?;
    Ok(arg.to_string())
}

/// The agents that come over Zenoh (`--remote`): `all` (`None`), or a list of ids.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RemoteIds(pub Option<std::collections::BTreeSet<crate::AgentId>>);

/// `--remote`: `all`, or agent ids separated by commas (`2,4`), each at least 1.
pub fn remote_ids(arg: &str) -> Result<RemoteIds, String> {
    if arg.trim() == "all" {
        return Ok(RemoteIds(None));
    }
    let ids = arg
        .split(',')
        .map(|w| match w.trim().parse::<crate::AgentId>() {
            Ok(id) if id >= 1 => Ok(id),
            _ => Err(format!(
                "--remote {arg:?}: {w:?} is not an agent id; give `all` or ids like 2,4"
            )),
        })
        .collect::<Result<_, _>>()?;
    Ok(RemoteIds(Some(ids)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn endpoints_and_remote_ids_parse_or_are_named() {
        assert_eq!(
            endpoint("tcp/127.0.0.1:7447").as_deref(),
            Ok("tcp/127.0.0.1:7447")
        );
        assert!(endpoint("udp/127.0.0.1:7447")
            .unwrap_err()
            .contains("tcp/HOST:PORT"));
        assert_eq!(remote_ids("all"), Ok(RemoteIds(None)));
        assert_eq!(remote_ids("4,2"), Ok(RemoteIds(Some([2, 4].into()))));
        for bad in ["0", "2,x", "", "-1"] {
            assert!(
                remote_ids(bad).unwrap_err().contains("not an agent id"),
                "{bad}"
            );
        }
    }

    #[test]
    fn durations_refuse_nan_infinities_negatives_and_absurd_sizes() {
        assert_eq!(seconds("0.5"), Ok(0.5));
        assert_eq!(seconds("20"), Ok(20.0));
        for bad in [
            "NaN", "nan", "inf", "-inf", "-1", "0", "1e300", "86401", "x", "",
        ] {
            let e = seconds(bad).unwrap_err();
            assert!(e.starts_with(&format!("{bad:?}")), "{bad}: {e}");
            assert!(!e.contains('\n'), "{e}");
        }
        assert_eq!(millis("300"), Ok(300));
        for bad in ["0", "-5", "NaN", "1.5", "3600001", "18446744073709551616"] {
            let e = millis(bad).unwrap_err();
            assert!(e.starts_with(&format!("{bad:?}")), "{bad}: {e}");
        }
    }

    #[test]
    fn counts_and_rates_stay_in_their_range() {
        assert_eq!(count("64", "agents", 2, 64), Ok(64));
        assert!(count("65", "agents", 2, 64)
            .unwrap_err()
            .contains("give 2 to 64"));
        assert!(count("1", "agents", 2, 64).is_err());
        assert!(count("-3", "agents", 2, 64).is_err());
        assert_eq!(step("0"), Ok(0));
        assert!(step("100000001").is_err());
        assert_eq!(rate("0.25"), Ok(0.25));
        for bad in ["NaN", "inf", "-0.1", "1.01", "p"] {
            assert!(rate(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn run_names_that_look_like_flags_are_refused() {
        assert_eq!(run_name("good-1"), Ok("good-1".into()));
        for bad in ["-rb", "--x", "-", "a_b", ""] {
            let e = run_name(bad).unwrap_err();
            assert!(e.contains(&format!("{bad:?}")), "{e}");
        }
    }
}
