//! The README's configuration tables are generated: each block between
//! `<!-- schema: NAME -->` and `<!-- /schema -->` must equal what
//! `tact plugins list --schema NAME --markdown` prints for the registered type, so that
//! the documented keys, defaults and ranges cannot drift from the code.

use std::path::Path;
use std::process::Command;

/// Every `(name, table text)` block of `readme`, in order.
fn schema_blocks(readme: &str) -> Vec<(String, String)> {
    let mut out = Vec::new();
    let mut rest = readme;
    while let Some(start) = rest.find("<!-- schema: ") {
        let after = &rest[start + "<!-- schema: ".len()..];
        let (name, body) = after
            .split_once(" -->")
            .expect("an opening marker ends in ` -->`");
        let (table, tail) = body
            .split_once("<!-- /schema -->")
            .unwrap_or_else(|| panic!("the schema block `{name}` has no `<!-- /schema -->`"));
        out.push((
            name.trim().to_string(),
            table.trim_start_matches('\n').to_string(),
        ));
        rest = tail;
    }
    out
}

#[test]
fn every_readme_schema_table_matches_the_registered_type() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let readme = std::fs::read_to_string(root.join("README.md")).unwrap();
    let blocks = schema_blocks(&readme);
    // The tables the README documents for the framework's own types and the pHRI states a
    // manifest edits most; a block removed by mistake fails here rather than passing with
    // nothing checked.
    for expected in [
        "posture",
        "Pause",
        "MakeContact",
        "RemoveContacts",
        "NavigateToHuman",
        "collision",
        "sim",
    ] {
        assert!(
            blocks.iter().any(|(n, _)| n == expected),
            "README.md has no `<!-- schema: {expected} -->` block"
        );
    }
    let mut stale = Vec::new();
    for (name, table) in &blocks {
        let out = Command::new(env!("CARGO_BIN_EXE_tact"))
            .args(["plugins", "list", "--schema", name, "--markdown"])
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "`tact plugins list --schema {name} --markdown` failed: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let generated = String::from_utf8(out.stdout).unwrap();
        if generated != *table {
            stale.push(format!(
                "README.md's table for `{name}` differs from the registered type; regenerate it \
                 with `cargo run -- plugins list --schema {name} --markdown`.\n\
                 README:\n{table}\ngenerated:\n{generated}"
            ));
        }
    }
    assert!(stale.is_empty(), "{}", stale.join("\n"));
}

#[test]
fn blocks_are_found_between_their_markers() {
    let text = "a\n<!-- schema: posture -->\n| k |\n<!-- /schema -->\nb <!-- schema: Pause -->\nx\n<!-- /schema -->";
    assert_eq!(
        schema_blocks(text),
        [
            ("posture".to_string(), "| k |\n".to_string()),
            ("Pause".to_string(), "x\n".to_string())
        ]
    );
}
