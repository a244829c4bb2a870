//! Where a field sits in a scenario file: the 1-based line of a dotted field such as
//! `corridor.turns[1].angle`, so that errors found after parsing (orderings, geometry)
//! carry `file:line` like the parse errors do.

use toml::de::{DeTable, DeValue};

/// The line of the first of `fields` that the file `text` spells out; when none is written
/// in full, the line of the deepest written table or array on the way to the first one
/// (e.g. `[params]` for a default `params.d_r`). `None` when the text does not parse or
/// holds none of it.
pub fn field_line(text: &str, fields: &[&str]) -> Option<usize> {
    let root = DeTable::parse(text).ok()?;
    let root = DeValue::Table(root.into_inner());
    let mut fallback = None;
    for field in fields {
        let (start, complete) = locate(&root, field);
        if complete {
            return start.map(|s| line_of(text, s));
        }
        fallback = fallback.or(start);
    }
    fallback.map(|s| line_of(text, s))
}

/// The byte offset of the deepest part of `field` found, and whether all of it was found.
fn locate(root: &DeValue<'_>, field: &str) -> (Option<usize>, bool) {
    let mut here = root;
    let mut start = None;
    for part in field.split('.') {
        // `turns[1]` is the key `turns`, then element 1
        let (key, indices) = match part.find('[') {
            Some(i) => (&part[..i], &part[i..]),
            None => (part, ""),
        };
        let mut steps: Vec<Result<&str, usize>> = vec![Ok(key)];
        for index in indices.split(['[', ']']).filter(|s| !s.is_empty()) {
            match index.parse() {
                Ok(i) => steps.push(Err(i)),
                Err(_) => return (start, false),
            }
        }
        for step in steps {
            let next = match step {
                Ok(key) => here.get(key),
                Err(i) => here.get(i),
            };
            match next {
                Some(v) => {
                    start = Some(v.span().start);
                    here = v.get_ref();
                }
                None => return (start, false),
            }
        }
    }
    (start, true)
}

fn line_of(text: &str, offset: usize) -> usize {
    text[..offset.min(text.len())].matches('\n').count() + 1
}

#[cfg(test)]
mod tests {
    use super::*;

    const TEXT: &str = "name = \"x\"\n\n[params]\nd_c = 0.5\n\n[corridor]\nfirst_length = 1.0\n\n[[corridor.turns]]\nangle = 30\n\n[[corridor.turns]]\nangle = 170\nlength = 2\n";

    #[test]
    fn finds_keys_tables_and_array_elements() {
        assert_eq!(field_line(TEXT, &["params.d_c"]), Some(4));
        assert_eq!(field_line(TEXT, &["corridor.first_length"]), Some(7));
        assert_eq!(field_line(TEXT, &["corridor.turns[1].angle"]), Some(13));
        assert_eq!(field_line(TEXT, &["corridor.turns[1].length"]), Some(14));
        let inline =
            "[corridor]\nfirst_length = 1\nturns = [\n  { angle = 30 },\n  { angle = 170 },\n]\n";
        assert_eq!(field_line(inline, &["corridor.turns[1]"]), Some(5));
        assert_eq!(field_line(inline, &["corridor.turns[1].angle"]), Some(5));
    }

    #[test]
    fn falls_back_to_the_first_written_field_then_the_deepest_table() {
        // d_r is not written: d_c is
        assert_eq!(field_line(TEXT, &["params.d_r", "params.d_c"]), Some(4));
        // neither is: the [params] table
        let line = field_line(TEXT, &["params.d_r", "params.d_n"]).unwrap();
        assert!(line == 3 || line == 4, "{line}");
        assert_eq!(field_line(TEXT, &["goal.radius"]), None);
        assert_eq!(field_line("not toml [", &["params.d_c"]), None);
    }
}
