//! The README's plugin guide shows the example plugin's own code: each block between
//! `<!-- example: NAME -->` and `<!-- /example -->` must equal the region of
//! examples/third_party_state/src/lib.rs between `// guide: NAME` and `// guide: end`, so
//! that the guide's code is code that compiles and is loaded by tests/cli_plugins.rs.

use std::collections::BTreeMap;
use std::path::Path;

/// The text between `open` + `NAME` + `close` and `end`, by NAME, in order of `text`.
fn regions(text: &str, open: &str, close: &str, end: &str) -> BTreeMap<String, String> {
    let mut out = BTreeMap::new();
    let mut rest = text;
    while let Some(start) = rest.find(open) {
        let after = &rest[start + open.len()..];
        let (name, body) = after.split_once(close).expect("a marker ends its line");
        let (region, tail) = body
            .split_once(end)
            .unwrap_or_else(|| panic!("region `{name}` has no `{}`", end.trim()));
        let previous = out.insert(name.trim().to_string(), region.to_string());
        assert!(previous.is_none(), "region `{name}` appears twice");
        rest = tail;
    }
    out
}

#[test]
fn the_readme_plugin_guide_shows_the_example_plugins_code() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let readme = std::fs::read_to_string(root.join("README.md")).unwrap();
    let source =
        std::fs::read_to_string(root.join("examples/third_party_state/src/lib.rs")).unwrap();
    let shown = regions(&readme, "<!-- example: ", " -->\n", "<!-- /example -->");
    let code = regions(&source, "// guide: ", "\n", "// guide: end\n");
    // The guide walks through a task, an observer, a state and the registration: each must
    // be shown, so that a block removed by mistake fails here instead of passing unchecked.
    let names: Vec<&str> = code.keys().map(String::as_str).collect();
    assert_eq!(names, ["observer", "register", "state", "task"]);
    assert_eq!(
        shown.keys().collect::<Vec<_>>(),
        code.keys().collect::<Vec<_>>()
    );
    for (name, block) in &shown {
        let body = block
            .strip_prefix("```rust\n")
            .and_then(|b| b.strip_suffix("```\n"))
            .unwrap_or_else(|| panic!("README block `{name}` is not one ```rust fence"));
        assert_eq!(
            body, code[name],
            "README block `{name}` differs from examples/third_party_state/src/lib.rs"
        );
    }
}
