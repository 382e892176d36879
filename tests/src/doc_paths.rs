//! The repository paths a document names, and which of them do not exist, so that a file
//! moved or renamed in the code cannot leave the documents pointing at nothing.
//!
//! What counts as a named path:
//! - every word (text between spaces, quotes, brackets, parentheses, backticks, `|`, `,`,
//!   `;` and `=`, in prose, code spans and code blocks alike) whose first component is one of
//!   [`ROOTS`], resolved from the repository root: `sim-core/src/load/plate.rs`,
//!   `tests/browser/run.sh`;
//! - every Markdown link target (`[text](target)`), resolved from the document's directory:
//!   `(api.md)`, `(../bench/lammps/README.md)`, `(img/viewer.png)`.
//!
//! A trailing `#anchor`, `:line` or sentence punctuation is cut off. Left out, because they
//! name no single file of the repository:
//! - URLs (anything with `://`, `mailto:`) and links to an anchor of the same page;
//! - globs and placeholders: a word with `*`, `?`, `{`, `}`, `<`, `>`, `$`, `...` or `…`, or
//!   with a component in [`PLACEHOLDERS`] (`configs/FILE.json`, `docs/WHAT.md`);
//! - what a run, a test or an install writes into the checkout, that is, what the root
//!   `.gitignore` ignores (`tests/artifacts/`, `web/node_modules/`, `bench/lammps/work/`).
//!
//! Files a run writes elsewhere (`DIR/summary.json`, `/tmp/r`) do not start with a root and so
//! are not taken for repository paths.

use std::path::{Component, Path, PathBuf};

/// The repository's top-level directories: a word starting with one of them names a path.
pub const ROOTS: &[&str] = &[
    "sim-core", "server", "web", "docs", "configs", "tests", "bench", ".ci",
];

/// Path components that stand for a name the reader fills in.
pub const PLACEHOLDERS: &[&str] = &[
    "DIR", "FILE", "ID", "RUN_ID", "NAME", "WHAT", "URL", "ADDR", "CRATE", "N", "I",
];

/// One path a document names, with the 1-based line it is named on.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct NamedPath {
    pub line: usize,
    /// The path relative to the repository root, as it will be looked up.
    pub path: String,
}

/// Patterns of the root `.gitignore` (one a line, `#` comments and blank lines dropped).
pub struct Ignored(Vec<String>);

impl Ignored {
    pub fn parse(gitignore: &str) -> Self {
        let patterns = gitignore
            .lines()
            .map(str::trim)
            .filter(|l| !l.is_empty() && !l.starts_with('#'))
            .map(|l| l.trim_end_matches('/').to_string())
            .collect();
        Ignored(patterns)
    }

    /// Whether git ignores `path` or a directory it lies in. Handles the three kinds of pattern
    /// the root `.gitignore` uses: anchored (`/tests/artifacts`), a name anywhere
    /// (`node_modules`) and an extension (`*.rrd`).
    pub fn covers(&self, path: &str) -> bool {
        let path = path.trim_end_matches('/');
        self.0.iter().any(|p| {
            if let Some(anchored) = p.strip_prefix('/') {
                path == anchored || path.starts_with(&format!("{anchored}/"))
            } else if let Some(ext) = p.strip_prefix('*') {
                path.ends_with(ext)
            } else {
                path.split('/').any(|c| c == p)
            }
        })
    }
}

/// Every repository path `text` names (see the module doc), for a document at `doc` (relative
/// to the repository root). The same path named twice on a line is listed once.
pub fn named_paths(text: &str, doc: &Path) -> Vec<NamedPath> {
    let doc_dir = doc.parent().unwrap_or(Path::new(""));
    let mut found = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let mut on_line: Vec<String> = Vec::new();
        let rooted = words(line).filter_map(|w| clean(w).filter(|p| has_root(p)));
        let linked = link_targets(line)
            .filter_map(clean)
            .filter_map(|t| resolve(doc_dir, &t));
        for path in rooted.chain(linked) {
            if !on_line.contains(&path) {
                on_line.push(path);
            }
        }
        found.extend(
            on_line
                .into_iter()
                .map(|path| NamedPath { line: i + 1, path }),
        );
    }
    found
}

/// The paths of `named` that do not exist under `root` (a path ending in `/` must be a
/// directory) and that git does not ignore.
pub fn missing<'a>(root: &Path, named: &'a [NamedPath], ignored: &Ignored) -> Vec<&'a NamedPath> {
    named
        .iter()
        .filter(|n| !ignored.covers(&n.path))
        .filter(|n| {
            let full = root.join(&n.path);
            if n.path.ends_with('/') {
                !full.is_dir()
            } else {
                !full.exists()
            }
        })
        .collect()
}

/// The words of a line: runs of characters between separators that cannot be part of a path.
fn words(line: &str) -> impl Iterator<Item = &str> {
    line.split(|c: char| c.is_whitespace() || "`'\"()[]|,;=".contains(c))
        .filter(|w| !w.is_empty())
}

/// The targets of the Markdown links on a line: what stands between `](` and `)`.
fn link_targets(line: &str) -> impl Iterator<Item = &str> + '_ {
    line.match_indices("](").filter_map(move |(at, _)| {
        let rest = &line[at + 2..];
        let target = &rest[..rest.find(')')?];
        target.split_whitespace().next()
    })
}

/// A word as a path: `None` for URLs, same-page anchors, globs and placeholders; otherwise
/// the word without a trailing anchor, line number or punctuation.
fn clean(word: &str) -> Option<String> {
    if word.contains("://") || word.starts_with("mailto:") || word.starts_with('#') {
        return None;
    }
    if word.contains("...") || word.contains(|c| "*?{}<>$…".contains(c)) {
        return None;
    }
    let word = word.split(['#', ':']).next()?;
    let word = word.trim_end_matches(['.', '!']);
    let word = word.strip_prefix("./").unwrap_or(word);
    let placeholder = word
        .split('/')
        .any(|c| PLACEHOLDERS.contains(&c.split('.').next().unwrap_or(c)));
    (!word.is_empty() && !placeholder).then(|| word.to_string())
}

fn has_root(path: &str) -> bool {
    path.split_once('/')
        .is_some_and(|(first, _)| ROOTS.contains(&first))
}

/// A link target relative to the document's directory, as a path from the repository root;
/// `None` for an absolute target or one that climbs out of the repository.
fn resolve(doc_dir: &Path, target: &str) -> Option<String> {
    if target.starts_with('/') {
        return None;
    }
    let mut parts: Vec<String> = Vec::new();
    for c in doc_dir.join(target).components() {
        match c {
            Component::Normal(s) => parts.push(s.to_string_lossy().into_owned()),
            Component::ParentDir => {
                parts.pop()?;
            }
            _ => {}
        }
    }
    let mut path = parts.join("/");
    if target.ends_with('/') {
        path.push('/');
    }
    Some(path)
}

/// The documents the check reads, relative to `root`: README.md, every `.md` under docs/ and
/// every README.md under bench/, sorted.
pub fn documents(root: &Path) -> Vec<PathBuf> {
    let mut docs = vec![PathBuf::from("README.md")];
    collect(root, Path::new("docs"), &|_| true, &mut docs);
    collect(root, Path::new("bench"), &|n| n == "README.md", &mut docs);
    docs.sort();
    docs
}

fn collect(root: &Path, dir: &Path, keep: &dyn Fn(&str) -> bool, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(root.join(dir)) else {
        return;
    };
    for entry in entries.flatten() {
        let rel = dir.join(entry.file_name());
        let name = entry.file_name().to_string_lossy().into_owned();
        if entry.path().is_dir() {
            collect(root, &rel, keep, out);
        } else if name.ends_with(".md") && keep(&name) {
            out.push(rel);
        }
    }
}
