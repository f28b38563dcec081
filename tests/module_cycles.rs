//! No two files of a crate import each other, directly or round a loop: every crate's modules,
//! read from their `crate::…`, `super::…` and `self::…` paths (test modules and comments left
//! out), form a graph without cycles. A cycle names its files.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// Each crate's source root: the workspace's members' `src` folders (read from `Cargo.toml`, so a
/// new crate is checked too) and the binary's.
fn crate_roots() -> Vec<String> {
    let manifest = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("Cargo.toml")).expect("Cargo.toml");
    let line = manifest.lines().find(|l| l.trim_start().starts_with("members")).expect("the workspace's members");
    let list = &line[line.find('[').expect("a list") + 1..line.rfind(']').expect("a list")];
    let mut roots: Vec<String> =
        list.split(',').map(|m| m.trim().trim_matches('"')).filter(|m| !m.is_empty()).map(|m| format!("{m}/src")).collect();
    roots.push("src".into());
    roots
}

type Module = Vec<String>;

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display())).flatten() {
        let p = e.path();
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// The module a file holds: `a/b.rs` and `a/b/mod.rs` are `a::b`; `lib.rs`, `main.rs` the root.
fn module_of(root: &Path, file: &Path) -> Module {
    let rel = file.strip_prefix(root).unwrap().with_extension("");
    let mut m: Module = rel.iter().map(|c| c.to_string_lossy().into_owned()).collect();
    if matches!(m.last().map(String::as_str), Some("mod" | "lib" | "main")) {
        m.pop();
    }
    m
}

/// The code of a file without its `#[cfg(test)]` module and without comments.
fn code(text: &str) -> String {
    let text = text.find("#[cfg(test)]\nmod tests").map_or(text, |i| &text[..i]);
    text.lines().map(|l| l.find("//").map_or(l, |i| &l[..i])).collect::<Vec<_>>().join("\n")
}

/// Every path in `code` that starts with `crate`, `super` or `self`, as its segments.
fn paths(code: &str) -> Vec<Vec<String>> {
    let bytes = code.as_bytes();
    let word = |b: u8| b.is_ascii_alphanumeric() || b == b'_';
    let mut out = Vec::new();
    let mut i = 0;
    while i < bytes.len() {
        if word(bytes[i]) && (i == 0 || !word(bytes[i - 1])) {
            let start = i;
            let mut segs = Vec::new();
            let mut j = i;
            loop {
                let s = j;
                while j < bytes.len() && word(bytes[j]) {
                    j += 1;
                }
                segs.push(code[s..j].to_string());
                if code[j..].starts_with("::") && j + 2 < bytes.len() && word(bytes[j + 2]) {
                    j += 2;
                } else {
                    break;
                }
            }
            if matches!(segs[0].as_str(), "crate" | "super" | "self") && segs.len() > 1 {
                out.push(segs);
            }
            i = j.max(start + 1);
        } else {
            i += 1;
        }
    }
    out
}

/// The module a path names, from the module `from` (the longest prefix that is a module).
fn target(from: &Module, path: &[String], modules: &BTreeSet<Module>) -> Option<Module> {
    let mut base: Module = if path[0] == "crate" { Vec::new() } else { from.clone() };
    let mut rest = if path[0] == "crate" { &path[1..] } else { path };
    while let Some(first) = rest.first() {
        match first.as_str() {
            "super" => {
                base.pop();
            }
            "self" => {}
            _ => break,
        }
        rest = &rest[1..];
    }
    base.extend(rest.iter().cloned());
    (1..=base.len()).rev().map(|k| base[..k].to_vec()).find(|m| modules.contains(m))
}

/// The import graph of one crate: module → modules it uses (not its own parents or children).
fn graph(root: &Path) -> BTreeMap<Module, BTreeSet<Module>> {
    let mut files = Vec::new();
    rust_files(root, &mut files);
    let modules: BTreeMap<Module, PathBuf> = files.iter().map(|f| (module_of(root, f), f.clone())).collect();
    let names: BTreeSet<Module> = modules.keys().cloned().collect();
    let nested = |a: &Module, b: &Module| a.starts_with(b) || b.starts_with(a);
    modules
        .iter()
        .map(|(m, f)| {
            let text = std::fs::read_to_string(f).unwrap();
            let uses = paths(&code(&text)).iter().filter_map(|p| target(m, p, &names)).filter(|t| !nested(t, m)).collect();
            (m.clone(), uses)
        })
        .collect()
}

/// A cycle of `g`, if it has one (depth-first search; the modules on the loop in order).
fn cycle(g: &BTreeMap<Module, BTreeSet<Module>>) -> Option<Vec<Module>> {
    #[derive(Clone, Copy, PartialEq)]
    enum Mark {
        Open,
        Done,
    }
    fn visit(
        m: &Module,
        g: &BTreeMap<Module, BTreeSet<Module>>,
        marks: &mut BTreeMap<Module, Mark>,
        stack: &mut Vec<Module>,
    ) -> Option<Vec<Module>> {
        marks.insert(m.clone(), Mark::Open);
        stack.push(m.clone());
        for n in g.get(m).into_iter().flatten() {
            match marks.get(n) {
                Some(Mark::Open) => return Some(stack[stack.iter().position(|s| s == n).unwrap()..].to_vec()),
                Some(Mark::Done) => {}
                None => {
                    if let Some(c) = visit(n, g, marks, stack) {
                        return Some(c);
                    }
                }
            }
        }
        stack.pop();
        marks.insert(m.clone(), Mark::Done);
        None
    }
    let mut marks = BTreeMap::new();
    for m in g.keys() {
        if !marks.contains_key(m) {
            if let Some(c) = visit(m, g, &mut marks, &mut Vec::new()) {
                return Some(c);
            }
        }
    }
    None
}

#[test]
fn no_crate_has_an_import_cycle_between_its_files() {
    let repo = Path::new(env!("CARGO_MANIFEST_DIR"));
    let roots = crate_roots();
    assert!(roots.len() >= 10, "the workspace has {} crates: {roots:?}", roots.len());
    for root in &roots {
        let g = graph(&repo.join(root));
        assert!(g.len() > 1, "{root}: no modules found");
        if let Some(c) = cycle(&g) {
            let names: Vec<String> = c.iter().map(|m| if m.is_empty() { "the crate root".into() } else { m.join("::") }).collect();
            panic!("{root}: the files import each other round a loop: {}", names.join(" → "));
        }
    }
}

/// The check finds a cycle when there is one.
#[test]
fn a_loop_of_imports_is_found() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("lib.rs"), "mod a;\nmod b;\nmod c;\n").unwrap();
    std::fs::write(dir.path().join("a.rs"), "use crate::b::B;\n").unwrap();
    std::fs::write(dir.path().join("b.rs"), "pub struct B; fn f() { super::c::g() }\n").unwrap();
    std::fs::write(dir.path().join("c.rs"), "// crate::a is only in a comment\npub fn g() { let _ = crate::a::A; }\n").unwrap();
    let g = graph(dir.path());
    let c = cycle(&g).expect("a → b → c → a is a cycle");
    assert_eq!(c.len(), 3);
    std::fs::write(dir.path().join("c.rs"), "// crate::a::A\npub fn g() {}\n").unwrap();
    assert!(cycle(&graph(dir.path())).is_none(), "a reference in a comment is not an import");
}
