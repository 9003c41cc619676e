//! The library's layers hold (docs/architecture.md): every `crate::` path in a module's code
//! (comments and `#[cfg(test)]` items left out) names a module of a lower layer. A module that
//! needs something from above has it in the wrong place; a new module must be given its layer
//! here and in the architecture page.

use std::collections::BTreeMap;
use std::path::Path;

/// The layers, bottom first: a module may use the modules of the layers below its own.
const LAYERS: &[&[&str]] = &[
    &[
        "text",
        "lanes",
        "parallel",
        "resources",
        "ledger",
        "exact",
        "comm",
    ],
    &["physics", "kernel", "particles", "analytic"],
    &["domain"],
    &["neighbours"],
    &["motion"],
    &["boundary"],
    &["scheme"],
    &["integrator"],
    &["diagnostics"],
    &["packing"],
    &["output"],
    &["records"],
    &["case"],
    &["apps"],
    &["run"],
    &["study", "analyse", "bench"],
];

fn layer_of(module: &str) -> Option<usize> {
    LAYERS.iter().position(|l| l.contains(&module))
}

/// The source without comments and string literals (each replaced by a space).
fn code_only(src: &str) -> String {
    let c: Vec<char> = src.chars().collect();
    let mut out = String::with_capacity(src.len());
    let mut i = 0;
    while i < c.len() {
        if c[i] == '/' && c.get(i + 1) == Some(&'/') {
            while i < c.len() && c[i] != '\n' {
                i += 1;
            }
        } else if c[i] == '/' && c.get(i + 1) == Some(&'*') {
            let mut depth = 0;
            while i < c.len() {
                if c[i] == '/' && c.get(i + 1) == Some(&'*') {
                    depth += 1;
                    i += 2;
                } else if c[i] == '*' && c.get(i + 1) == Some(&'/') {
                    depth -= 1;
                    i += 2;
                    if depth == 0 {
                        break;
                    }
                } else {
                    i += 1;
                }
            }
            out.push(' ');
        } else if c[i] == 'r' && matches!(c.get(i + 1), Some('#') | Some('"')) {
            // a raw string r#"…"#
            let mut j = i + 1;
            let mut hashes = 0;
            while c.get(j) == Some(&'#') {
                hashes += 1;
                j += 1;
            }
            if c.get(j) != Some(&'"') {
                out.push(c[i]);
                i += 1;
                continue;
            }
            j += 1;
            while j < c.len() {
                if c[j] == '"' && (1..=hashes).all(|k| c.get(j + k) == Some(&'#')) {
                    j += 1 + hashes;
                    break;
                }
                j += 1;
            }
            i = j;
            out.push(' ');
        } else if c[i] == '"' {
            i += 1;
            while i < c.len() && c[i] != '"' {
                i += if c[i] == '\\' { 2 } else { 1 };
            }
            i += 1;
            out.push(' ');
        } else if c[i] == '\'' && (c.get(i + 2) == Some(&'\'') || c.get(i + 1) == Some(&'\\')) {
            // a char literal ('"', '\''); a lifetime has no closing quote
            i += if c[i + 1] == '\\' { 2 } else { 1 };
            while i < c.len() && c[i] != '\'' {
                i += 1;
            }
            i += 1;
            out.push(' ');
        } else {
            out.push(c[i]);
            i += 1;
        }
    }
    out
}

/// `code` without its `#[cfg(test)]` items (to the `;` or the matching `}` of each).
fn without_tests(code: &str) -> String {
    let mut s = code.to_string();
    while let Some(at) = s.find("#[cfg(test)]") {
        let b = s.as_bytes();
        let mut j = at + "#[cfg(test)]".len();
        let mut depth = 0usize;
        while j < b.len() {
            match b[j] {
                b'{' => depth += 1,
                b'}' => {
                    depth -= 1;
                    if depth == 0 {
                        break;
                    }
                }
                b';' if depth == 0 => break,
                _ => {}
            }
            j += 1;
        }
        s.replace_range(at..(j + 1).min(s.len()), " ");
    }
    s
}

/// The top modules named by `crate::` paths in `code`: `crate::a::…` and `crate::{a, b::…}`.
fn used_modules(code: &str) -> Vec<String> {
    let mut out = Vec::new();
    let ident = |s: &str| -> String {
        s.trim_start()
            .chars()
            .take_while(|c| c.is_alphanumeric() || *c == '_')
            .collect()
    };
    for (k, _) in code.match_indices("crate::") {
        // `sph_energy_crate::` or `my_crate::` are not `crate::`
        if code[..k]
            .chars()
            .next_back()
            .is_some_and(|c| c.is_alphanumeric() || c == '_')
        {
            continue;
        }
        let rest = &code[k + "crate::".len()..];
        if let Some(group) = rest.strip_prefix('{') {
            // the first segment of each comma-separated path at the group's top level
            let mut depth = 0;
            let mut start = true;
            for (n, ch) in group.char_indices() {
                match ch {
                    '{' => depth += 1,
                    '}' if depth == 0 => break,
                    '}' => depth -= 1,
                    ',' if depth == 0 => start = true,
                    _ if start && !ch.is_whitespace() => {
                        out.push(ident(&group[n..]));
                        start = false;
                    }
                    _ => {}
                }
            }
        } else {
            out.push(ident(rest));
        }
    }
    out.retain(|m| !m.is_empty() && m != "self");
    out
}

/// Every upward or unplaced use, as "file: module (layer) uses target (layer)".
fn violations(files: &BTreeMap<String, String>) -> Vec<String> {
    let mut bad = Vec::new();
    for (rel, src) in files {
        let top = rel
            .split('/')
            .next()
            .unwrap()
            .trim_end_matches(".rs")
            .to_string();
        let Some(own) = layer_of(&top) else {
            bad.push(format!("{rel}: module `{top}` has no layer"));
            continue;
        };
        for used in used_modules(&without_tests(&code_only(src))) {
            if used == top {
                continue;
            }
            match layer_of(&used) {
                Some(l) if l < own => {}
                Some(l) => bad.push(format!(
                    "{rel}: `{top}` (layer {own}) uses `{used}` (layer {l}), not below it"
                )),
                None => bad.push(format!("{rel}: uses `{used}`, which has no layer")),
            }
        }
    }
    bad
}

fn sources(dir: &Path, root: &Path, out: &mut BTreeMap<String, String>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            sources(&path, root, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            let rel = path
                .strip_prefix(root)
                .unwrap()
                .to_string_lossy()
                .replace('\\', "/");
            let name = path.file_name().unwrap().to_string_lossy();
            // the crate root, and the files that hold only tests
            if rel != "lib.rs" && !name.ends_with("tests.rs") && rel != "test_util.rs" {
                out.insert(rel, std::fs::read_to_string(&path).unwrap());
            }
        }
    }
}

#[test]
fn no_module_uses_a_module_above_it() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = BTreeMap::new();
    sources(&root, &root, &mut files);
    assert!(files.len() > 50, "found {} source files", files.len());
    let bad = violations(&files);
    assert!(
        bad.is_empty(),
        "imports against the layers:\n{}",
        bad.join("\n")
    );
    // every module of lib.rs is placed
    let lib = std::fs::read_to_string(root.join("lib.rs")).unwrap();
    for line in lib.lines() {
        if let Some(m) = line.strip_prefix("pub mod ") {
            let m = m.trim_end_matches(';');
            assert!(layer_of(m).is_some(), "module `{m}` of lib.rs has no layer");
        }
    }
}

#[test]
fn the_check_sees_what_it_must_and_nothing_else() {
    let file = |rel: &str, src: &str| BTreeMap::from([(rel.to_string(), src.to_string())]);
    // upward, in each spelling
    for src in [
        "use crate::run::Driver;",
        "fn f() { crate::case::Case::default(); }",
        "use crate::{text::W, run::{A, B}};",
    ] {
        let v = violations(&file("particles.rs", src));
        assert_eq!(v.len(), 1, "{src}: {v:?}");
    }
    // downward, in comments, strings, test items or its own module: not counted
    for src in [
        "use crate::kernel::W;\nuse crate::particles::Vec2;",
        "// see crate::run::Driver\n/// [`crate::case::Case`]\nfn f() {}",
        "/* crate::run */ fn g() -> &'static str { \"crate::run::x\" }",
        "#[cfg(test)]\nmod tests {\n    use crate::run::Driver;\n    fn h() { let c = '{'; }\n}",
        "#[cfg(test)]\nuse crate::apps::X;\nfn k() {}",
        "use crate::scheme::X;",
    ] {
        let v = violations(&file("scheme/mod.rs", src));
        assert!(v.is_empty(), "{src}: {v:?}");
    }
    assert_eq!(violations(&file("newthing.rs", "fn f() {}")).len(), 1);
}
