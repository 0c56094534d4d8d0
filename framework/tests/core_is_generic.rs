//! The core names no bundled robot, none of their links and no scenario (issue 15 §1).
//!
//! Scans the code of framework/src (comments, doc comments and `#[cfg(test)]` items
//! skipped: examples in prose may name Pepper) for
//! - identifiers and string literals containing a bundled robot's name (the folders of
//!   plugins/robots and the `<robot name>` of their URDFs) or a scenario word, compared
//!   per word part (`HUMAN_CONTACT_FORCE` → `human`, `contact`, `force`; `naoqi` is not `nao`);
//! - string literals naming a link of a bundled URDF (`"HeadLink"`, `"l_gripper"`).
//!
//! The robot and link names are read from the URDFs at test time, so the list follows the
//! models. `CORE_IS_GENERIC_SRC` points the scan at another tree (to show it failing on an
//! older checkout).

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

/// Scenario words that must not appear in the core: the pHRI scenario and its props.
const SCENARIO_WORDS: [&str; 3] = ["phri", "juliette", "tablet"];

/// Link names of the bundled URDFs that are also generic words of the core, with why:
/// `gaze` is the gaze task's type name (the human model's gaze frame is named after the
/// concept, not the other way round).
const GENERIC_LINK_NAMES: [&str; 1] = ["gaze"];

#[derive(Clone, Debug, PartialEq)]
enum Token {
    Ident(String),
    Str(String),
    Punct(char),
}

/// The identifiers, string literals and punctuation of Rust source, with their line;
/// comments dropped, char literals and lifetimes skipped.
fn lex(src: &str) -> Vec<(Token, usize)> {
    let s: Vec<char> = src.chars().collect();
    let (mut i, mut line, mut out) = (0, 1, Vec::new());
    let starts = |i: usize, p: &str| p.chars().enumerate().all(|(k, c)| s.get(i + k) == Some(&c));
    while i < s.len() {
        let c = s[i];
        if c == '\n' {
            line += 1;
            i += 1;
        } else if starts(i, "//") {
            while i < s.len() && s[i] != '\n' {
                i += 1;
            }
        } else if starts(i, "/*") {
            let mut depth = 0;
            loop {
                if starts(i, "/*") {
                    depth += 1;
                    i += 2;
                } else if starts(i, "*/") {
                    depth -= 1;
                    i += 2;
                } else {
                    line += (s[i] == '\n') as usize;
                    i += 1;
                }
                if depth == 0 || i >= s.len() {
                    break;
                }
            }
        } else if c == 'r' && (s.get(i + 1) == Some(&'"') || s.get(i + 1) == Some(&'#')) && {
            let mut k = i + 1;
            while s.get(k) == Some(&'#') {
                k += 1;
            }
            s.get(k) == Some(&'"')
        } {
            // Raw string r#"…"#: ends at a quote followed by as many hashes.
            let mut k = i + 1;
            while s[k] == '#' {
                k += 1;
            }
            let hashes = k - i - 1;
            let start = k + 1;
            let mut end = start;
            while !(s[end] == '"' && (1..=hashes).all(|h| s.get(end + h) == Some(&'#'))) {
                end += 1;
            }
            let text: String = s[start..end].iter().collect();
            out.push((Token::Str(text.clone()), line));
            line += text.matches('\n').count();
            i = end + 1 + hashes;
        } else if c == '"' {
            let mut text = String::new();
            let mut k = i + 1;
            while s[k] != '"' {
                if s[k] == '\\' {
                    k += 1;
                }
                text.push(s[k]);
                k += 1;
            }
            out.push((Token::Str(text.clone()), line));
            line += text.matches('\n').count();
            i = k + 1;
        } else if c == '\'' {
            // A char literal ('x', '\n', '\u{..}') is skipped whole; a lifetime's quote alone.
            if s.get(i + 1) == Some(&'\\') {
                let mut k = i + 2;
                while s[k] != '\'' {
                    k += 1;
                }
                i = k + 1;
            } else if s.get(i + 2) == Some(&'\'') {
                i += 3;
            } else {
                i += 1;
            }
        } else if c.is_alphabetic() || c == '_' {
            let mut k = i;
            while k < s.len() && (s[k].is_alphanumeric() || s[k] == '_') {
                k += 1;
            }
            out.push((Token::Ident(s[i..k].iter().collect()), line));
            i = k;
        } else {
            if !c.is_whitespace() {
                out.push((Token::Punct(c), line));
            }
            i += 1;
        }
    }
    out
}

/// The tokens outside `#[cfg(test)]` items (a module, function or `mod x;` line).
fn without_test_items(tokens: Vec<(Token, usize)>) -> Vec<(Token, usize)> {
    let cfg_test = |t: &[(Token, usize)]| {
        let want = [
            Token::Punct('#'),
            Token::Punct('['),
            Token::Ident("cfg".into()),
            Token::Punct('('),
            Token::Ident("test".into()),
            Token::Punct(')'),
            Token::Punct(']'),
        ];
        t.len() >= want.len() && t.iter().zip(&want).all(|((a, _), b)| a == b)
    };
    let mut out = Vec::new();
    let mut i = 0;
    while i < tokens.len() {
        if !cfg_test(&tokens[i..]) {
            out.push(tokens[i].clone());
            i += 1;
            continue;
        }
        let mut k = i + 7;
        while k < tokens.len() && !matches!(tokens[k].0, Token::Punct('{') | Token::Punct(';')) {
            k += 1;
        }
        if k < tokens.len() && tokens[k].0 == Token::Punct('{') {
            let mut depth = 0;
            while k < tokens.len() {
                match tokens[k].0 {
                    Token::Punct('{') => depth += 1,
                    Token::Punct('}') => {
                        depth -= 1;
                        if depth == 0 {
                            break;
                        }
                    }
                    _ => {}
                }
                k += 1;
            }
        }
        i = k + 1;
    }
    out
}

/// The lower-case word parts of an identifier: split at `_` and camel-case humps.
fn word_parts(ident: &str) -> Vec<String> {
    let mut parts = Vec::new();
    for piece in ident.split('_') {
        let chars: Vec<char> = piece.chars().collect();
        let mut start = 0;
        for k in 1..chars.len() {
            let hump = chars[k].is_uppercase()
                && (chars[k - 1].is_lowercase()
                    || chars[k - 1].is_numeric()
                    || chars.get(k + 1).is_some_and(|c| c.is_lowercase()));
            if hump {
                parts.push(chars[start..k].iter().collect::<String>().to_lowercase());
                start = k;
            }
        }
        if start < chars.len() {
            parts.push(chars[start..].iter().collect::<String>().to_lowercase());
        }
    }
    parts
}

/// The words of a string literal that could be identifiers or link names.
fn literal_words(text: &str) -> impl Iterator<Item = &str> {
    text.split(|c: char| !(c.is_alphanumeric() || c == '_'))
        .filter(|w| !w.is_empty())
}

/// What the core must not name.
struct Forbidden {
    /// Lower-case robot names and scenario words.
    words: BTreeSet<String>,
    /// Link names of the bundled URDFs.
    links: BTreeSet<String>,
}

/// Every `attr="…"` value of `<tag …>` elements in an XML text.
fn xml_names(xml: &str, tag: &str) -> Vec<String> {
    let mut out = Vec::new();
    let open = format!("<{tag}");
    for (at, _) in xml.match_indices(&open) {
        let rest = &xml[at + open.len()..];
        if !rest.starts_with(char::is_whitespace) {
            continue;
        }
        let head = &rest[..rest.find('>').unwrap_or(rest.len())];
        if let Some(n) = head.find("name=\"") {
            let v = &head[n + 6..];
            out.push(v[..v.find('"').unwrap_or(v.len())].to_string());
        }
    }
    out
}

fn forbidden(robots_dir: &Path) -> Forbidden {
    let mut words: BTreeSet<String> = SCENARIO_WORDS.iter().map(|w| w.to_string()).collect();
    let mut links = BTreeSet::new();
    for entry in std::fs::read_dir(robots_dir).unwrap() {
        let dir = entry.unwrap().path();
        words.insert(dir.file_name().unwrap().to_string_lossy().to_lowercase());
        let Ok(urdfs) = std::fs::read_dir(dir.join("urdf")) else {
            continue;
        };
        for u in urdfs {
            let u = u.unwrap().path();
            let xml = std::fs::read_to_string(&u).unwrap();
            words.extend(xml_names(&xml, "robot").iter().map(|n| n.to_lowercase()));
            links.extend(xml_names(&xml, "link"));
        }
    }
    for generic in GENERIC_LINK_NAMES {
        links.remove(generic);
    }
    Forbidden { words, links }
}

/// Every `file:line: what` naming something forbidden in `src`.
fn scan_source(file: &str, src: &str, f: &Forbidden) -> Vec<String> {
    let mut hits = Vec::new();
    let names_a_word = |ident: &str| word_parts(ident).into_iter().find(|p| f.words.contains(p));
    for (token, line) in without_test_items(lex(src)) {
        match token {
            Token::Ident(id) => {
                if let Some(w) = names_a_word(&id) {
                    hits.push(format!("{file}:{line}: identifier `{id}` names `{w}`"));
                }
            }
            Token::Str(text) => {
                for w in literal_words(&text) {
                    if f.links.contains(w) {
                        hits.push(format!("{file}:{line}: \"{text}\" names the link `{w}`"));
                        break;
                    }
                    if let Some(n) = names_a_word(w) {
                        hits.push(format!("{file}:{line}: \"{text}\" names `{n}`"));
                        break;
                    }
                }
            }
            Token::Punct(_) => {}
        }
    }
    hits
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// Files declared as `#[cfg(test)] mod name;` (test modules in their own file).
fn test_module_files(files: &[PathBuf]) -> BTreeSet<PathBuf> {
    let mut out = BTreeSet::new();
    for f in files {
        let tokens = lex(&std::fs::read_to_string(f).unwrap());
        for w in tokens.windows(10) {
            let is_decl = matches!(&w[7].0, Token::Ident(m) if m == "mod")
                && matches!(w[9].0, Token::Punct(';'))
                && w[0].0 == Token::Punct('#')
                && w[4].0 == Token::Ident("test".into());
            if let (true, Token::Ident(name)) = (is_decl, &w[8].0) {
                let stem = f.file_stem().unwrap();
                let dir = if stem == "mod" || stem == "lib" {
                    f.parent().unwrap().to_path_buf()
                } else {
                    f.with_extension("")
                };
                out.insert(dir.join(format!("{name}.rs")));
                out.insert(dir.join(name).join("mod.rs"));
            }
        }
    }
    out
}

#[test]
fn framework_src_names_no_bundled_robot_link_or_scenario() {
    let manifest_dir = Path::new(env!("CARGO_MANIFEST_DIR"));
    let src = std::env::var_os("CORE_IS_GENERIC_SRC")
        .map(PathBuf::from)
        .unwrap_or_else(|| manifest_dir.join("src"));
    let f = forbidden(&manifest_dir.join("../plugins/robots"));
    // The list read from the models is not empty (else the scan would pass vacuously):
    // Pepper, NAO and the human model, their hundreds of links.
    assert!(
        f.words.contains("pepper") && f.words.contains("human"),
        "{:?}",
        f.words
    );
    assert!(f.links.contains("HeadLink") && f.links.contains("l_gripper"));
    let mut files = Vec::new();
    rust_files(&src, &mut files);
    files.sort();
    let skip = test_module_files(&files);
    let mut hits = Vec::new();
    for file in files.iter().filter(|p| !skip.contains(*p)) {
        let shown = file
            .strip_prefix(&src)
            .unwrap_or(file)
            .display()
            .to_string();
        hits.extend(scan_source(
            &shown,
            &std::fs::read_to_string(file).unwrap(),
            &f,
        ));
    }
    assert!(
        hits.is_empty(),
        "framework/src names {} bundled robot, link or scenario word(s):\n{}",
        hits.len(),
        hits.join("\n")
    );
}

#[test]
fn the_scan_finds_names_in_code_and_skips_comments_and_test_items() {
    let f = Forbidden {
        words: ["pepper", "phri"].map(String::from).into(),
        links: ["HeadLink"].map(String::from).into(),
    };
    let src = r##"
//! Pepper in a doc comment is prose.
/* and "HeadLink" in a block comment too */
fn frame() -> &'static str { "HeadLink" }
const PHRI_STEP: char = '"';
fn naoqi_bridge() { let s = r#"pepper.encoders"#; }
#[cfg(test)]
mod tests { fn pepper() { "HeadLink"; } }
fn after() { pepper_motor(); }
"##;
    let hits = scan_source("x.rs", src, &f);
    assert_eq!(
        hits,
        [
            "x.rs:4: \"HeadLink\" names the link `HeadLink`",
            "x.rs:5: identifier `PHRI_STEP` names `phri`",
            "x.rs:6: \"pepper.encoders\" names `pepper`",
            "x.rs:9: identifier `pepper_motor` names `pepper`",
        ]
    );
}
