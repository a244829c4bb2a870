//! The gain `c1` of the link term `f1` (3.11): a number, or `"rule"`, the thesis's own
//! normalisation of it.
//!
//! # The rule
//! Thesis 3.3 sets `c1 = 9.77` without a formula, and `9.77 = 1/((N-1)(D_r - D_c)^4)` at its
//! values (N = 5, D_r = 0.7, D_c = 0.3: `1/(4 * 0.4^4) = 9.766`). That normalisation makes
//! the whole of f1's repulsive side, `sum_j w_ij (d_ij - D_r)^n` over at most N-1 links of
//! weight at most 1, worth at most 1 when every link sits at `D_c`: the same order as f2 and
//! f3 at their limits. With `f1_power = n` the rule is `c1 = 1/((N-1)(D_r - D_c)^n)`.
//!
//! It balances only the repulsive side: at `D_n` a link pulls with
//! `c1 (D_n - D_r)^n = 0.079` per unit weight at the thesis's values, about 13 times weaker.
//! Writing `c1 = "rule"` keeps the thesis's balance when `D_r` or `N` change; with
//! `D_r = 0.5` it gives `c1 = 156.25` (as in the `chapter3-balanced` preset).

use serde::de::{self, Visitor};
use serde::{Deserialize, Deserializer, Serialize, Serializer};
use std::fmt;

/// The gain `c1` as written in a scenario: a number, or the rule of the module docs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum C1 {
    /// This value.
    Value(f64),
    /// `1/((N-1)(D_r - D_c)^n)`, from the parameters it belongs to.
    Rule,
}

impl C1 {
    /// The gain for a flock of `agents` with these `D_r`, `D_c` and `f1_power`.
    pub fn value(self, agents: usize, d_r: f64, d_c: f64, f1_power: u32) -> f64 {
        match self {
            C1::Value(v) => v,
            C1::Rule => 1.0 / ((agents as f64 - 1.0) * (d_r - d_c).powi(f1_power as i32)),
        }
    }
}

/// `c1` as a record states it: the number in force and, when the rule produced it, the
/// rule with the values it was computed from, so a reader need not derive it again.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct C1InForce {
    /// The gain the controller used.
    pub value: f64,
    /// `1/((N-1)(D_r - D_c)^n) = 1/((5-1)(0.5-0.3)^4)` when the scenario wrote `"rule"`;
    /// absent for a number.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rule: Option<String>,
}

impl C1InForce {
    /// `c1` for a flock of `agents` with these `D_r`, `D_c` and `f1_power`.
    pub fn of(c1: C1, agents: usize, d_r: f64, d_c: f64, f1_power: u32) -> Self {
        Self {
            value: c1.value(agents, d_r, d_c, f1_power),
            rule: (c1 == C1::Rule).then(|| {
                format!("1/((N-1)(D_r - D_c)^n) = 1/(({agents}-1)({d_r}-{d_c})^{f1_power})")
            }),
        }
    }
}

impl Serialize for C1 {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            C1::Value(v) => s.serialize_f64(*v),
            C1::Rule => s.serialize_str("rule"),
        }
    }
}

impl<'de> Deserialize<'de> for C1 {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct Gain;
        impl Visitor<'_> for Gain {
            type Value = C1;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a number or \"rule\"")
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<C1, E> {
                Ok(C1::Value(v))
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<C1, E> {
                Ok(C1::Value(v as f64))
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<C1, E> {
                Ok(C1::Value(v as f64))
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<C1, E> {
                match v {
                    "rule" => Ok(C1::Rule),
                    other => Err(E::invalid_value(de::Unexpected::Str(other), &self)),
                }
            }
        }
        d.deserialize_any(Gain)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_rule_gives_the_thesis_value_and_the_balanced_one() {
        let thesis = C1::Rule.value(5, 0.7, 0.3, 4);
        assert_eq!((thesis * 100.0).round() / 100.0, 9.77);
        assert!((thesis - 9.765625).abs() < 1e-9);
        assert!((C1::Rule.value(5, 0.5, 0.3, 4) - 156.25).abs() < 1e-9);
        // more agents, a weaker gain per link; a quadratic f1 uses the square
        assert!((C1::Rule.value(11, 0.7, 0.3, 4) - 9.765625 * 0.4).abs() < 1e-9);
        assert!((C1::Rule.value(5, 0.7, 0.3, 2) - 1.5625).abs() < 1e-9);
        assert_eq!(C1::Value(2.5).value(5, 0.7, 0.3, 4), 2.5);
        let ruled = C1InForce::of(C1::Rule, 5, 0.5, 0.3, 4);
        assert!((ruled.value - 156.25).abs() < 1e-9);
        assert_eq!(
            ruled.rule.as_deref(),
            Some("1/((N-1)(D_r - D_c)^n) = 1/((5-1)(0.5-0.3)^4)")
        );
        assert_eq!(
            C1InForce::of(C1::Value(9.77), 5, 0.7, 0.3, 4),
            C1InForce {
                value: 9.77,
                rule: None
            }
        );
    }

    #[test]
    fn reads_a_number_or_rule_and_names_anything_else() {
        #[derive(Deserialize, Serialize)]
        struct T {
            c1: C1,
        }
        let read = |s: &str| serde_json::from_str::<T>(s).map(|t| t.c1);
        assert_eq!(read(r#"{"c1": 3}"#).unwrap(), C1::Value(3.0));
        assert_eq!(read(r#"{"c1": -3}"#).unwrap(), C1::Value(-3.0));
        assert_eq!(read(r#"{"c1": 9.77}"#).unwrap(), C1::Value(9.77));
        assert_eq!(read(r#"{"c1": "rule"}"#).unwrap(), C1::Rule);
        let e = read(r#"{"c1": "rules"}"#).unwrap_err().to_string();
        assert!(
            e.contains("\"rules\"") && e.contains("a number or \"rule\""),
            "{e}"
        );
        assert_eq!(
            serde_json::to_string(&T { c1: C1::Rule }).unwrap(),
            r#"{"c1":"rule"}"#
        );
        assert_eq!(
            serde_json::to_string(&T {
                c1: C1::Value(9.77)
            })
            .unwrap(),
            r#"{"c1":9.77}"#
        );
    }
}
