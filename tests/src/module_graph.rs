//! The import graph of the workspace's crates, read from their `use` lines: which module of a
//! crate imports which (for cycles between modules, between the folders of one parent and from
//! a module up to its own ancestor), and which workspace crates each crate imports (for
//! layering). Text-level, as rustfmt writes the code: a `use` item runs to its `;`, an inline
//! module closes at a `}` with its own indentation, and the `#[cfg(test)]` modules are left out
//! (test code may import anything it tests).

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// One source file of a crate: its module path below the crate root (empty for lib.rs or
/// main.rs) and its text.
#[derive(Clone, Debug)]
pub struct SourceFile {
    pub module: Vec<String>,
    pub path: PathBuf,
    pub text: String,
}

/// An import of module `to` by module `from` (paths joined with `::`, "crate" for the root).
#[derive(Clone, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub struct Import {
    pub from: String,
    pub to: String,
    /// Where: file and line.
    pub at: String,
}

/// The source files under `src` (a crate's src directory) with their module paths.
pub fn read_crate(src: &Path) -> Vec<SourceFile> {
    let mut files = Vec::new();
    let mut dirs = vec![src.to_path_buf()];
    while let Some(dir) = dirs.pop() {
        let entries = std::fs::read_dir(&dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display()));
        for entry in entries {
            let path = entry.expect("directory entry").path();
            if path.is_dir() {
                dirs.push(path);
            } else if path.extension().is_some_and(|x| x == "rs") {
                let relative = path.strip_prefix(src).expect("below src");
                let text = std::fs::read_to_string(&path)
                    .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
                files.push(SourceFile {
                    module: module_of(relative),
                    path,
                    text,
                });
            }
        }
    }
    files.sort_by(|a, b| a.module.cmp(&b.module));
    without_test_files(files)
}

/// The files left when those of `#[cfg(test)] mod x;` declarations (with or without a
/// `#[path]`) are taken out: test code may import anything it tests.
fn without_test_files(files: Vec<SourceFile>) -> Vec<SourceFile> {
    let mut test_modules = BTreeSet::new();
    let mut test_paths = BTreeSet::new();
    for file in &files {
        let lines: Vec<&str> = file.text.lines().map(str::trim).collect();
        for (k, line) in lines.iter().enumerate() {
            if *line != "#[cfg(test)]" {
                continue;
            }
            let mut next = k + 1;
            let path = lines.get(next).and_then(|l| {
                let p = l.strip_prefix("#[path = \"")?.strip_suffix("\"]")?;
                next += 1;
                Some(p)
            });
            let Some(name) = lines
                .get(next)
                .and_then(|l| l.strip_prefix("mod ")?.strip_suffix(';'))
            else {
                continue;
            };
            match path {
                Some(p) => {
                    let dir = file.path.parent().unwrap_or(Path::new(""));
                    test_paths.insert(dir.join(p));
                }
                None => {
                    let mut module = file.module.clone();
                    module.push(name.to_string());
                    test_modules.insert(module);
                }
            }
        }
    }
    files
        .into_iter()
        .filter(|f| !test_modules.contains(&f.module) && !test_paths.contains(&f.path))
        .collect()
}

/// `a/b.rs` and `a/b/mod.rs` are module a::b; lib.rs and main.rs the root.
fn module_of(relative: &Path) -> Vec<String> {
    let mut parts: Vec<String> = relative
        .iter()
        .map(|p| p.to_string_lossy().into_owned())
        .collect();
    let last = parts.pop().expect("a file name");
    let stem = last.trim_end_matches(".rs");
    if !(stem == "mod" || (parts.is_empty() && (stem == "lib" || stem == "main"))) {
        parts.push(stem.to_string());
    }
    parts
}

fn name(module: &[String]) -> String {
    match module.is_empty() {
        true => "crate".to_string(),
        false => module.join("::"),
    }
}

/// A `use` item of a file: the module it is written in (a file's or an inline module's path),
/// the path list it imports (braces expanded) and its line.
struct UseItem {
    module: Vec<String>,
    paths: Vec<Vec<String>>,
    line: usize,
    /// A `pub use` (of any visibility): a re-export.
    public: bool,
}

/// The `use` items of a file outside its `#[cfg(test)]` modules.
fn use_items(file: &SourceFile) -> Vec<UseItem> {
    let lines: Vec<&str> = file.text.lines().collect();
    let mut items = Vec::new();
    // Open inline modules: (indentation, name); a test module's lines are skipped entirely.
    let mut inline: Vec<(usize, String)> = Vec::new();
    let mut skip_until: Option<String> = None;
    let mut k = 0;
    while k < lines.len() {
        let line = lines[k];
        let indent = line.len() - line.trim_start().len();
        let trimmed = line.trim();
        k += 1;
        if let Some(end) = &skip_until {
            if line == end {
                skip_until = None;
            }
            continue;
        }
        if inline
            .last()
            .is_some_and(|(i, _)| *i == indent && trimmed == "}")
        {
            inline.pop();
            continue;
        }
        if trimmed == "#[cfg(test)]" {
            let next = lines.get(k).map_or("", |l| l.trim());
            if inline_module_name(next).is_some() {
                skip_until = Some(format!("{}}}", " ".repeat(indent)));
                k += 1;
            }
            continue;
        }
        if let Some(m) = inline_module_name(trimmed) {
            inline.push((indent, m));
            continue;
        }
        let Some(rest) = use_body(trimmed) else {
            // Paths written out in the code (`report::markdown(..)`, `super::Row`) are imports
            // too; comments are not code.
            let paths = code_paths(trimmed);
            if !paths.is_empty() && !trimmed.starts_with("//") {
                let mut module = file.module.clone();
                module.extend(inline.iter().map(|(_, m)| m.clone()));
                items.push(UseItem {
                    module,
                    paths,
                    line: k,
                    public: false,
                });
            }
            continue;
        };
        let public = trimmed.starts_with("pub");
        let first_line = k;
        let mut text = rest.to_string();
        while !text.trim_end().ends_with(';') && k < lines.len() {
            text.push(' ');
            text.push_str(lines[k].trim());
            k += 1;
        }
        let text = without_renames(&text);
        let text = text.trim_end_matches(';');
        let mut module = file.module.clone();
        module.extend(inline.iter().map(|(_, m)| m.clone()));
        items.push(UseItem {
            module,
            paths: expand(text),
            line: first_line,
            public,
        });
    }
    items
}

/// The paths of two or more segments in a line of code (`a::b`, `super::c::D`), outside string
/// literals and a trailing comment; which of them are this crate's modules is decided later.
fn code_paths(line: &str) -> Vec<Vec<String>> {
    let mut code = String::new();
    let mut in_string = false;
    let mut previous = ' ';
    for c in line.chars() {
        if !in_string && c == '/' && previous == '/' {
            code.pop();
            break;
        }
        if c == '"' && previous != '\\' {
            in_string = !in_string;
        } else if !in_string {
            code.push(c);
        }
        previous = c;
    }
    code.split(|c: char| !(c.is_alphanumeric() || c == '_' || c == ':'))
        .filter(|token| token.contains("::"))
        .map(|token| {
            token
                .split("::")
                .filter(|s| !s.is_empty())
                .map(str::to_string)
                .collect::<Vec<_>>()
        })
        .filter(|path| path.len() >= 2)
        .collect()
}

/// The name of an inline module opened on this line (`mod x {`), if it is one.
fn inline_module_name(trimmed: &str) -> Option<String> {
    let rest = trimmed
        .trim_start_matches("pub(crate) ")
        .trim_start_matches("pub(super) ")
        .trim_start_matches("pub ");
    let name = rest.strip_prefix("mod ")?.strip_suffix(" {")?;
    Some(name.to_string())
}

/// What follows `use` on a line that starts a use item (with any visibility).
fn use_body(trimmed: &str) -> Option<&str> {
    let rest = match trimmed.strip_prefix("pub") {
        Some(r) if r.starts_with(' ') => r.trim_start(),
        Some(r) if r.starts_with('(') => r.split_once(')')?.1.trim_start(),
        _ => trimmed,
    };
    rest.strip_prefix("use ")
}

/// The text of a use item without whitespace and without renames (`x as y` keeps x).
fn without_renames(text: &str) -> String {
    let mut out = String::new();
    let mut tokens = text.split_whitespace();
    while let Some(token) = tokens.next() {
        if token == "as" {
            // The new name, then whatever punctuation closes it (`,`, `}`, `;`).
            let renamed = tokens.next().unwrap_or("");
            out.extend(
                renamed
                    .chars()
                    .skip_while(|c| c.is_alphanumeric() || *c == '_'),
            );
        } else {
            out.push_str(token);
        }
    }
    out
}

/// `a::{b, c::{d, e}}` (without whitespace) as [a::b, a::c::d, a::c::e]; `self` in a list is
/// the list's prefix.
fn expand(text: &str) -> Vec<Vec<String>> {
    let text = text.trim_start_matches("::");
    let Some(open) = text.find('{') else {
        return vec![text.split("::").map(str::to_string).collect()];
    };
    let prefix: Vec<String> = text[..open]
        .trim_end_matches("::")
        .split("::")
        .filter(|s| !s.is_empty())
        .map(str::to_string)
        .collect();
    let inner = &text[open + 1..text.rfind('}').expect("a closing brace")];
    let mut out = Vec::new();
    for part in split_top_level(inner) {
        for tail in expand(part) {
            let mut path = prefix.clone();
            path.extend(tail.into_iter().filter(|s| s != "self"));
            out.push(path);
        }
    }
    out
}

/// The comma-separated parts of a brace list, not splitting inside nested braces.
fn split_top_level(inner: &str) -> Vec<&str> {
    let (mut parts, mut depth, mut start) = (Vec::new(), 0, 0);
    for (i, c) in inner.char_indices() {
        match c {
            '{' => depth += 1,
            '}' => depth -= 1,
            ',' if depth == 0 => {
                parts.push(&inner[start..i]);
                start = i + 1;
            }
            _ => {}
        }
    }
    parts.push(&inner[start..]);
    parts.into_iter().filter(|p| !p.is_empty()).collect()
}

/// The module a path imported from `module` lands in (the longest prefix that is a module of
/// the crate), or None for a path into another crate.
fn resolve(
    module: &[String],
    path: &[String],
    modules: &BTreeSet<Vec<String>>,
) -> Option<Vec<String>> {
    let mut base: Vec<String> = Vec::new();
    let mut rest = path;
    match path.first().map(String::as_str) {
        Some("crate") => rest = &path[1..],
        Some("self") => {
            base = module.to_vec();
            rest = &path[1..];
        }
        Some("super") => {
            base = module.to_vec();
            while rest.first().is_some_and(|s| s == "super") {
                base.pop();
                rest = &rest[1..];
            }
        }
        // A child module of this one, named without `self::`.
        Some(first) if modules.contains(&[module, &[first.to_string()]].concat()) => {
            base = module.to_vec();
        }
        _ => return None,
    }
    let full: Vec<String> = base.into_iter().chain(rest.iter().cloned()).collect();
    (0..=full.len())
        .rev()
        .map(|n| full[..n].to_vec())
        .find(|prefix| modules.contains(prefix))
}

/// The imports between different modules of one crate. Inline modules count as part of their
/// file's module; a `pub use` of a submodule's item (a parent re-exporting its children) is
/// not an import.
pub fn imports(files: &[SourceFile]) -> Vec<Import> {
    let file_modules: BTreeSet<Vec<String>> = files.iter().map(|f| f.module.clone()).collect();
    let mut modules = file_modules.clone();
    let mut out = BTreeSet::new();
    let items: Vec<(&SourceFile, Vec<UseItem>)> = files.iter().map(|f| (f, use_items(f))).collect();
    for (_, file_items) in &items {
        modules.extend(file_items.iter().map(|i| i.module.clone()));
    }
    // An inline module's path maps to its file's.
    let file_of = |m: Vec<String>| -> Vec<String> {
        (0..=m.len())
            .rev()
            .map(|n| m[..n].to_vec())
            .find(|p| file_modules.contains(p))
            .unwrap_or_default()
    };
    for (file, file_items) in &items {
        for item in file_items {
            for path in &item.paths {
                let Some(target) = resolve(&item.module, path, &modules) else {
                    continue;
                };
                let target = file_of(target);
                // A module re-exporting an item of its own submodule is a facade over it,
                // not a use of it.
                let facade = item.public && target.starts_with(&file.module);
                if target != file.module && !facade {
                    out.insert(Import {
                        from: name(&file.module),
                        to: name(&target),
                        at: format!("{}:{}", file.path.display(), item.line),
                    });
                }
            }
        }
    }
    out.into_iter().collect()
}

/// The import cycles: each strongly connected set of two or more modules, with the imports
/// between its members.
pub fn cycles(imports: &[Import]) -> Vec<Vec<Import>> {
    let mut graph: BTreeMap<&str, BTreeSet<&str>> = BTreeMap::new();
    for i in imports {
        graph.entry(&i.from).or_default().insert(&i.to);
        graph.entry(&i.to).or_default();
    }
    let reach = |start: &str| -> BTreeSet<String> {
        let mut seen = BTreeSet::new();
        let mut todo = vec![start.to_string()];
        while let Some(m) = todo.pop() {
            for next in &graph[m.as_str()] {
                if seen.insert(next.to_string()) {
                    todo.push(next.to_string());
                }
            }
        }
        seen
    };
    let reachable: BTreeMap<&str, BTreeSet<String>> =
        graph.keys().map(|&m| (m, reach(m))).collect();
    let mut done = BTreeSet::new();
    let mut out = Vec::new();
    for &m in graph.keys() {
        if done.contains(m) || !reachable[m].contains(m) {
            continue;
        }
        let members: BTreeSet<&str> = graph
            .keys()
            .copied()
            .filter(|&o| reachable[m].contains(o) && reachable[o].contains(m))
            .collect();
        done.extend(members.iter().copied());
        out.push(
            imports
                .iter()
                .filter(|i| members.contains(i.from.as_str()) && members.contains(i.to.as_str()))
                .cloned()
                .collect(),
        );
    }
    out
}

/// A module name as written in an [`Import`] ("crate" for the root) as its path.
fn path_of(name: &str) -> Vec<&str> {
    match name {
        "crate" => Vec::new(),
        _ => name.split("::").collect(),
    }
}

/// The imports of a module from one of its own ancestors (its parent folder's `mod.rs`, or the
/// crate root): a parent is the facade and factory of its children, so a child that needs
/// something of it needs it from a module of its own instead.
pub fn upward_imports(imports: &[Import]) -> Vec<Import> {
    imports
        .iter()
        .filter(|i| {
            let (from, to) = (path_of(&i.from), path_of(&i.to));
            to.len() < from.len() && from.starts_with(&to)
        })
        .cloned()
        .collect()
}

/// The import cycles between folders: every import between two modules that are not each
/// other's ancestor is read as one between the two children of their deepest common ancestor
/// that hold them (`a::x::p` importing `a::y::q` is `a::x` importing `a::y`), and the cycles
/// of that graph are returned, each import naming the one it stands for.
pub fn folder_cycles(imports: &[Import]) -> Vec<Vec<Import>> {
    let mut lifted = Vec::new();
    for i in imports {
        let (from, to) = (path_of(&i.from), path_of(&i.to));
        let common = from.iter().zip(&to).take_while(|(a, b)| a == b).count();
        if common == from.len() || common == to.len() {
            continue;
        }
        lifted.push(Import {
            from: name(
                &from[..=common]
                    .iter()
                    .map(|s| s.to_string())
                    .collect::<Vec<_>>(),
            ),
            to: name(
                &to[..=common]
                    .iter()
                    .map(|s| s.to_string())
                    .collect::<Vec<_>>(),
            ),
            at: format!("{} -> {} at {}", i.from, i.to, i.at),
        });
    }
    lifted.sort();
    lifted.dedup_by(|a, b| a.from == b.from && a.to == b.to);
    cycles(&lifted)
}

/// The workspace crates (by their Rust name, `sim_core`) that a crate's files import.
pub fn crates_used(files: &[SourceFile], workspace: &[&str]) -> BTreeSet<String> {
    let mut out = BTreeSet::new();
    for file in files {
        for item in use_items(file) {
            for path in item.paths {
                if let Some(first) = path.first().filter(|f| workspace.contains(&f.as_str())) {
                    out.insert(first.clone());
                }
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn crate_of(files: &[(&str, &str)]) -> Vec<SourceFile> {
        files
            .iter()
            .map(|(path, text)| SourceFile {
                module: module_of(Path::new(path)),
                path: PathBuf::from(path),
                text: text.to_string(),
            })
            .collect()
    }

    #[test]
    fn module_paths_follow_the_file_layout() {
        for (file, module) in [
            ("lib.rs", ""),
            ("main.rs", ""),
            ("a.rs", "a"),
            ("a/mod.rs", "a"),
            ("a/b.rs", "a::b"),
        ] {
            let want: Vec<String> = module
                .split("::")
                .filter(|s| !s.is_empty())
                .map(str::to_string)
                .collect();
            assert_eq!(module_of(Path::new(file)), want, "{file}");
        }
    }

    #[test]
    fn use_lists_expand_to_paths() {
        let paths = expand("crate::a::{self,b::{C,D},E}");
        let joined: Vec<String> = paths.iter().map(|p| p.join("::")).collect();
        assert_eq!(
            joined,
            [
                "crate::a",
                "crate::a::b::C",
                "crate::a::b::D",
                "crate::a::E"
            ]
        );
        assert_eq!(expand("super::X")[0], ["super", "X"]);
        let renamed = without_renames("std::fmt::{Write as _, self as f};");
        assert_eq!(renamed, "std::fmt::{Write,self};");
    }

    #[test]
    fn a_parent_and_child_importing_each_other_is_a_cycle() {
        // As analysis/mod.rs and transition.rs were: the parent uses the child's function, the
        // child the parent's type through `super::`.
        let files = crate_of(&[
            ("lib.rs", "pub mod analysis;\n"),
            (
                "analysis/mod.rs",
                "pub mod transition;\nuse crate::stats::mean;\nuse transition::largest_drop;\n\npub struct Curves;\npub use transition::Fall;\n",
            ),
            ("analysis/transition.rs", "use super::Curves;\n"),
            ("stats.rs", "pub fn mean() {}\n"),
        ]);
        let found = cycles(&imports(&files));
        assert_eq!(found.len(), 1, "{found:?}");
        let pairs: Vec<(&str, &str)> = found[0]
            .iter()
            .map(|i| (i.from.as_str(), i.to.as_str()))
            .collect();
        assert_eq!(
            pairs,
            [
                ("analysis", "analysis::transition"),
                ("analysis::transition", "analysis")
            ]
        );
    }

    #[test]
    fn a_parent_re_exporting_its_child_is_no_cycle() {
        let files = crate_of(&[
            ("lib.rs", "pub mod load;\n"),
            (
                "load/mod.rs",
                "mod impact;\npub use impact::Impact;\npub trait Load {}\n",
            ),
            ("load/impact.rs", "use super::Load;\n"),
        ]);
        let all = imports(&files);
        assert!(cycles(&all).is_empty(), "{all:?}");
        assert_eq!(all.len(), 1, "{all:?}");
    }

    #[test]
    fn paths_in_code_are_imports_too() {
        // As variants/mod.rs and report.rs: the parent calls `report::markdown`, the child
        // imports the parent's types.
        let files = crate_of(&[
            ("lib.rs", "pub mod variants;\n"),
            (
                "variants/mod.rs",
                "mod report;\npub struct Variant;\nfn f() {\n    let text = report::markdown(\"a::b\"); // x::y\n}\n",
            ),
            ("variants/report.rs", "use super::Variant;\n"),
        ]);
        let found = cycles(&imports(&files));
        assert_eq!(found.len(), 1, "{found:?}");
        assert_eq!(
            code_paths("x = \"std::a\"; // b::c"),
            Vec::<Vec<String>>::new()
        );
        assert_eq!(code_paths("let v = Vec::<u8>::new(); d::E"), [["d", "E"]]);
    }

    #[test]
    fn folders_that_need_each_other_are_a_cycle_though_no_two_modules_are() {
        // As dynamics and integrator were: the kernels used the integrators' contract, the
        // integrators the kernels' state; no module imports back the module that imports it.
        let files = crate_of(&[
            ("lib.rs", "pub mod dynamics;\npub mod integrator;\n"),
            ("dynamics/mod.rs", "pub mod kernel;\npub mod state;\n"),
            (
                "dynamics/kernel.rs",
                "use crate::integrator::contract::Evaluation;\n",
            ),
            ("dynamics/state.rs", "pub struct State;\n"),
            ("integrator/mod.rs", "pub mod contract;\npub mod verlet;\n"),
            ("integrator/contract.rs", "pub struct Evaluation;\n"),
            (
                "integrator/verlet.rs",
                "use crate::dynamics::state::State;\n",
            ),
        ]);
        let all = imports(&files);
        assert!(cycles(&all).is_empty(), "{all:?}");
        let found = folder_cycles(&all);
        assert_eq!(found.len(), 1, "{found:?}");
        let pairs: Vec<(&str, &str)> = found[0]
            .iter()
            .map(|i| (i.from.as_str(), i.to.as_str()))
            .collect();
        assert_eq!(
            pairs,
            [("dynamics", "integrator"), ("integrator", "dynamics")]
        );
        assert!(found[0][0]
            .at
            .contains("dynamics::kernel -> integrator::contract"));
        // Nested folders are lifted to the children of their deepest common ancestor.
        let nested = crate_of(&[
            ("lib.rs", "pub mod bond;\n"),
            ("bond/mod.rs", "pub mod beam;\npub mod simd;\n"),
            ("bond/beam/mod.rs", "pub mod entry;\n"),
            ("bond/beam/entry.rs", "use crate::bond::simd::F4;\n"),
            (
                "bond/simd.rs",
                "fn f() {\n    crate::bond::beam::entry::g();\n}\n",
            ),
        ]);
        let found = folder_cycles(&imports(&nested));
        assert_eq!(found.len(), 1, "{found:?}");
        assert_eq!(found[0][0].from, "bond::beam");
        assert!(folder_cycles(&imports(&files[..6])).is_empty());
    }

    #[test]
    fn a_child_importing_its_parent_is_an_upward_import() {
        // As load/pressure was: it used the Load trait of load/mod.rs, whose enum of all
        // loads re-exports (and so uses) the pressure: a cycle the facade rule let through.
        let files = crate_of(&[
            ("lib.rs", "pub mod load;\npub struct Mesh;\n"),
            (
                "load/mod.rs",
                "pub mod pressure;\npub use pressure::Pressure;\npub trait Load {}\n",
            ),
            ("load/pressure.rs", "use super::Load;\nuse crate::Mesh;\n"),
        ]);
        let all = imports(&files);
        assert!(cycles(&all).is_empty(), "{all:?}");
        let up = upward_imports(&all);
        let pairs: Vec<(&str, &str)> = up
            .iter()
            .map(|i| (i.from.as_str(), i.to.as_str()))
            .collect();
        assert_eq!(
            pairs,
            [("load::pressure", "crate"), ("load::pressure", "load")]
        );
        // A trait in a module of its own, imported from there, is no upward import.
        let fixed = crate_of(&[
            ("lib.rs", "pub mod load;\npub mod mesh;\n"),
            ("mesh.rs", "pub struct Mesh;\n"),
            (
                "load/mod.rs",
                "pub mod pressure;\npub mod traits;\npub use traits::Load;\n",
            ),
            ("load/traits.rs", "pub trait Load {}\n"),
            (
                "load/pressure.rs",
                "use super::traits::Load;\nuse crate::mesh::Mesh;\n",
            ),
        ]);
        let all = imports(&fixed);
        assert!(upward_imports(&all).is_empty(), "{all:?}");
        assert!(folder_cycles(&all).is_empty(), "{all:?}");
    }

    #[test]
    fn test_files_are_left_out() {
        let files = crate_of(&[
            ("lib.rs", "pub mod a;\npub mod b;\n"),
            ("a/mod.rs", "pub mod x;\n#[cfg(test)]\nmod tests;\n"),
            ("a/x.rs", ""),
            ("a/tests.rs", "use super::*;\n"),
            (
                "b.rs",
                "#[cfg(test)]\n#[path = \"b_tests.rs\"]\nmod tests;\n",
            ),
            ("b_tests.rs", "use crate::a::x;\n"),
        ]);
        let kept: Vec<String> = without_test_files(files)
            .iter()
            .map(|f| f.path.display().to_string())
            .collect();
        assert_eq!(kept, ["lib.rs", "a/mod.rs", "a/x.rs", "b.rs"]);
    }

    #[test]
    fn a_cycle_through_three_files_and_nested_lists_is_found() {
        let files = crate_of(&[
            ("main.rs", "mod a;\nmod b;\nmod c;\n"),
            ("a.rs", "use crate::{b::{X, Y}, other};\n"),
            ("b.rs", "pub(crate) use super::c::Z;\n"),
            (
                "c.rs",
                "fn g() {\n    use crate::a::{\n        W,\n    };\n}\n",
            ),
        ]);
        let found = cycles(&imports(&files));
        assert_eq!(found.len(), 1, "{found:?}");
        assert_eq!(found[0].len(), 3, "{found:?}");
    }

    #[test]
    fn test_modules_inline_modules_and_other_crates_make_no_cycle() {
        let files = crate_of(&[
            ("lib.rs", "mod a;\nmod b;\nuse serde::Serialize;\n"),
            (
                "a.rs",
                "use crate::b::X;\nmod inner {\n    use super::Y;\n}\n\n#[cfg(test)]\nmod tests {\n    use super::*;\n    use crate::b::helper;\n}\n",
            ),
            (
                "b.rs",
                "use sim_core::Mesh;\npub struct X;\n\n#[cfg(test)]\nmod tests {\n    use crate::a::Y;\n}\n",
            ),
        ]);
        let all = imports(&files);
        assert!(cycles(&all).is_empty(), "{all:?}");
        assert_eq!(all.len(), 1, "{all:?}");
        let used = crates_used(&files, &["sim_core", "shellfrag_wire"]);
        assert_eq!(used.into_iter().collect::<Vec<_>>(), ["sim_core"]);
    }
}
