//! The world's access control over Zenoh, generated from the run: with mutual TLS, the
//! world knows each connected agent by its certificate's common name
//! ([`super::bundle::agent_name`]), and Zenoh's `access_control` (default deny) lets that
//! subject do what agent `id` of the run does, on its own keys only:
//!
//! | flow | messages | keys |
//! |---|---|---|
//! | in | `put` | its input, `tether/<run>/agent/<id>/input` |
//! | in | `declare_subscriber` | its view, `tether/<run>/agent/<id>/view` |
//! | in | `query` | its join, `tether/<run>/join/<id>`, and the configuration |
//! | in | `liveliness_token` | its token, `tether/<run>/alive/agent/<id>/*` |
//! | in | `declare_liveliness_subscriber`, `liveliness_query` | the world's token |
//! | out | `put` | its view |
//! | out | `reply` | its join and the configuration |
//! | out | `declare_subscriber`, `declare_queryable`, `liveliness_token`, `declare_liveliness_subscriber` | what the world declares for it: the inputs, its join, the configuration, the tokens |
//!
//! Nothing else crosses: not another agent's views or inputs, not a subscription to `**`,
//! not a put on a view key; a peer whose certificate names no agent of the run gets nothing.

use super::bundle::agent_name;
use super::key_exprs;
use crate::view::AgentId;
use serde_json::{json, Value};

/// The `access_control` section of the world's Zenoh configuration for run `run` (a run
/// name, or `*` for any run of the keystore) whose agents `ids` come over Zenoh.
pub fn policy(run: &str, ids: impl IntoIterator<Item = AgentId>) -> Value {
    let (mut rules, mut subjects, mut policies) = (Vec::new(), Vec::new(), Vec::new());
    let world_token = key_exprs::world_token(run);
    let config = key_exprs::config(run);
    for id in ids {
        let (input, view, join) = (
            key_exprs::input(run, id),
            key_exprs::view(run, id),
            key_exprs::join(run, id),
        );
        let token = format!("tether/{run}/alive/agent/{id}/*");
        let rule = |name: &str, flow: &str, messages: &[&str], keys: &[&str]| {
            json!({
                "id": format!("{name}-{id}"),
                "permission": "allow",
                "flows": [flow],
                "messages": messages,
                "key_exprs": keys,
            })
        };
        let own = [
            rule("input", "ingress", &["put"], &[&input]),
            rule("view", "ingress", &["declare_subscriber"], &[&view]),
            rule("join", "ingress", &["query"], &[&join, &config]),
            rule("token", "ingress", &["liveliness_token"], &[&token]),
            rule(
                "watch",
                "ingress",
                &["declare_liveliness_subscriber", "liveliness_query"],
                &[&world_token],
            ),
            rule("views", "egress", &["put"], &[&view]),
            rule("answers", "egress", &["reply"], &[&join, &config]),
            rule(
                "declared",
                "egress",
                &[
                    "declare_subscriber",
                    "declare_queryable",
                    "liveliness_token",
                    "declare_liveliness_subscriber",
                ],
                &[
                    &key_exprs::inputs(run),
                    &join,
                    &config,
                    &world_token,
                    &key_exprs::agent_tokens(run),
                ],
            ),
        ];
        let names: Vec<Value> = own.iter().map(|r| r["id"].clone()).collect();
        rules.extend(own);
        subjects
            .push(json!({ "id": format!("agent-{id}"), "cert_common_names": [agent_name(id)] }));
        policies.push(json!({ "rules": names, "subjects": [format!("agent-{id}")] }));
    }
    json!({
        "enabled": true,
        "default_permission": "deny",
        "rules": rules,
        "subjects": subjects,
        "policies": policies,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_agent_gets_its_own_keys_and_zenoh_takes_the_policy() {
        let p = policy("r1", [2, 4]);
        assert_eq!(p["default_permission"], "deny");
        assert_eq!(p["subjects"][1]["cert_common_names"][0], "tether-agent-4");
        let rules = p["rules"].as_array().unwrap();
        let of = |id: &str| rules.iter().find(|r| r["id"] == id).unwrap().clone();
        assert_eq!(of("input-2")["key_exprs"][0], "tether/r1/agent/2/input");
        assert_eq!(of("views-4")["key_exprs"][0], "tether/r1/agent/4/view");
        assert_eq!(p["policies"][0]["subjects"][0], "agent-2");
        // no rule of agent 2 names a key of agent 4's
        for r in rules
            .iter()
            .filter(|r| r["id"].as_str().unwrap().ends_with("-2"))
        {
            assert!(!r["key_exprs"].to_string().contains("/4/"), "{r}");
        }
        // zenoh reads it (names of messages and flows as its AclMessage spells them)
        let mut c = zenoh::Config::default();
        c.insert_json5("access_control", &p.to_string()).unwrap();
        let any = policy("*", 1..=3);
        c.insert_json5("access_control", &any.to_string()).unwrap();
    }
}
