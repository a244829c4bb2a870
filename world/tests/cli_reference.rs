//! The CLI reference, `docs/reference/cli.md`, is what the binaries say of themselves: it
//! is generated from their clap definitions (`tether-world cli-reference`), and this test
//! fails when the page and the binaries drift apart.

use tether_tests::{describe, stdout, workspace_root, WorldCmd};

#[test]
fn the_cli_reference_is_the_binaries_own() {
    let o = WorldCmd::new(["cli-reference"]).succeeds();
    let generated = stdout(&o);
    for binary in ["tether-world", "tether-agent", "tether-leader"] {
        assert!(
            generated.contains(&format!("# `{binary}`\n")),
            "{binary} has its part: {}",
            describe(&o)
        );
    }
    assert!(
        generated.contains("## `tether-world run`"),
        "every subcommand"
    );
    assert!(
        generated.contains("`--deadline-ms <DEADLINE_MS>`"),
        "every option"
    );
    assert!(
        !generated.contains("`tether-world pong`"),
        "hidden ones are not"
    );
    let path = workspace_root().join("docs/reference/cli.md");
    let page = std::fs::read_to_string(&path).expect("docs/reference/cli.md");
    assert!(
        page == generated,
        "{} differs from the binaries: regenerate it with \
         `./target/release/tether-world cli-reference > docs/reference/cli.md`",
        path.display()
    );
}
