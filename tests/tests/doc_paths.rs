//! Every repository path the documents name exists: README.md, docs/**/*.md and
//! bench/**/README.md, read by the rule of `shellfrag_e2e::doc_paths` (paths starting with a
//! top-level directory, and link targets; URLs, globs, placeholders and git-ignored output
//! left out).

use shellfrag_e2e::doc_paths::{documents, missing, named_paths, Ignored, NamedPath};
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("the workspace")
        .to_path_buf()
}

fn ignored(root: &Path) -> Ignored {
    Ignored::parse(&std::fs::read_to_string(root.join(".gitignore")).unwrap_or_default())
}

#[test]
fn every_path_the_docs_name_exists() {
    let root = root();
    let ignored = ignored(&root);
    let docs = documents(&root);
    assert!(
        docs.len() > 10,
        "found only {docs:?}: is the repository root right?"
    );
    let mut problems = Vec::new();
    let mut checked = 0;
    for doc in &docs {
        let text = std::fs::read_to_string(root.join(doc)).unwrap();
        let named = named_paths(&text, doc);
        checked += named.len();
        for m in missing(&root, &named, &ignored) {
            problems.push(format!("{}:{}: {}", doc.display(), m.line, m.path));
        }
    }
    assert!(checked > 100, "only {checked} paths named in all the docs");
    assert!(
        problems.is_empty(),
        "{} paths named in the docs do not exist:\n{}",
        problems.len(),
        problems.join("\n")
    );
}

fn paths(named: &[NamedPath]) -> Vec<(usize, &str)> {
    named.iter().map(|n| (n.line, n.path.as_str())).collect()
}

#[test]
fn a_missing_path_is_reported_with_its_line() {
    let root = root();
    let text = "# A doc\n\
        This check is in `tests/src/doc_paths.rs`.\n\
        The stable step was in `sim-core/src/dynamics/stability.rs` and\n\
        [the wire](../server/wire/src/positions.rs#encodings).\n";
    let doc = Path::new("docs/example.md");
    let named = named_paths(text, doc);
    assert_eq!(
        paths(&named),
        [
            (2, "tests/src/doc_paths.rs"),
            (3, "sim-core/src/dynamics/stability.rs"),
            (4, "server/wire/src/positions.rs"),
        ]
    );
    let missing: Vec<_> = missing(&root, &named, &ignored(&root))
        .into_iter()
        .map(|m| (m.line, m.path.as_str()))
        .collect();
    assert_eq!(
        missing,
        [
            (3, "sim-core/src/dynamics/stability.rs"),
            (4, "server/wire/src/positions.rs")
        ]
    );
}

#[test]
fn urls_globs_and_placeholders_are_not_paths_and_ignored_outputs_not_missing() {
    let root = root();
    let text = "See <https://example.org/docs/x.md> and [it](http://a/b.md), [up](#units).\n\
        `shellfrag analyze --input impact/shard_*.csv`, `configs/paper-*.json`,\n\
        `DIR/summary.json`, `docs/WHAT.md`, `tests/{a,b}.rs`, `web/node_modules/three/...`,\n\
        `<data-dir>/runs/<id>/`, `$CARGO_TARGET_DIR/release/shellfrag`, `/tmp/r`.\n\
        Screenshots go to `tests/artifacts/`, the venv to `bench/lammps/.venv`,\n\
        a recording to `tests/recording/run.rrd`.\n";
    let named = named_paths(text, Path::new("README.md"));
    assert_eq!(
        paths(&named),
        [
            (5, "tests/artifacts/"),
            (5, "bench/lammps/.venv"),
            (6, "tests/recording/run.rrd")
        ],
        "only the ignored outputs are named paths"
    );
    assert!(missing(&root, &named, &ignored(&root)).is_empty());
}

#[test]
fn link_targets_resolve_from_the_document_and_trailing_text_is_cut() {
    let text = "[api](api.md), [map](../README.md#map), ![p](img/viewer.png)\n\
        `docs/model.md: Units`, in sim-core/src/config/mod.rs. `./test.sh`, `.ci/run`\n";
    let named = named_paths(text, Path::new("docs/viewer.md"));
    assert_eq!(
        paths(&named),
        [
            (1, "docs/api.md"),
            (1, "README.md"),
            (1, "docs/img/viewer.png"),
            (2, "docs/model.md"),
            (2, "sim-core/src/config/mod.rs"),
            (2, ".ci/run"),
        ]
    );
}
