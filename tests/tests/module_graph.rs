//! The house rules for imports, read from every crate's `use` lines: no cycle between the
//! modules of a crate, none between the folders of one parent, no module importing its own
//! ancestor, and no crate importing one of its own layer or above.

use shellfrag_e2e::module_graph::{
    crates_used, cycles, folder_cycles, imports, read_crate, upward_imports, Import,
};
use std::path::{Path, PathBuf};

/// The workspace's crates bottom up, by layer: a crate may import only crates of the layers
/// below its own. (Directory, Rust name.)
const LAYERS: &[&[(&str, &str)]] = &[
    &[
        ("sim-core", "sim_core"),
        ("server/palette", "shellfrag_palette"),
    ],
    &[
        ("server/wire", "shellfrag_wire"),
        ("server/files", "shellfrag_files"),
        ("server/record", "shellfrag_record"),
    ],
    &[("server/study", "shellfrag_study")],
    &[("server/serve", "shellfrag_serve")],
    &[("server", "shellfrag")],
    &[("tests", "shellfrag_e2e")],
];

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("the workspace")
        .to_path_buf()
}

#[test]
fn every_workspace_member_has_a_layer() {
    let manifest = std::fs::read_to_string(root().join("Cargo.toml")).unwrap();
    let members_start = manifest.find("members = [").expect("a members list");
    let list = &manifest[members_start..];
    let list = &list[..list.find(']').expect("the list's end")];
    let members: Vec<&str> = list.split('"').skip(1).step_by(2).collect();
    let layered: Vec<&str> = LAYERS.iter().flat_map(|l| l.iter().map(|c| c.0)).collect();
    let mut sorted_members = members.clone();
    sorted_members.sort();
    let mut sorted_layered = layered.clone();
    sorted_layered.sort();
    assert_eq!(sorted_members, sorted_layered, "members {members:?}");
}

/// Each crate's imports, with the crate's Rust name.
fn all_imports() -> Vec<(&'static str, Vec<Import>)> {
    LAYERS
        .iter()
        .flat_map(|l| l.iter())
        .map(|(dir, name)| {
            let files = read_crate(&root().join(dir).join("src"));
            assert!(files.len() > 1, "{dir}: {} files", files.len());
            (*name, imports(&files))
        })
        .collect()
}

/// Fails with every cycle `find` reports in any crate, edge by edge.
fn assert_no_cycles(what: &str, find: fn(&[Import]) -> Vec<Vec<Import>>) {
    let mut found = Vec::new();
    for (name, imports) in all_imports() {
        for cycle in find(&imports) {
            let edges: Vec<String> = cycle
                .iter()
                .map(|i| format!("  {} -> {} ({})", i.from, i.to, i.at))
                .collect();
            found.push(format!("{name}:\n{}", edges.join("\n")));
        }
    }
    assert!(found.is_empty(), "{what}:\n{}", found.join("\n"));
}

#[test]
fn no_module_imports_form_a_cycle() {
    assert_no_cycles("import cycles between modules", cycles);
}

#[test]
fn no_folders_of_one_parent_need_each_other() {
    assert_no_cycles("folders that import each other", folder_cycles);
}

#[test]
fn no_module_imports_its_own_ancestor() {
    let mut found = Vec::new();
    for (name, imports) in all_imports() {
        for i in upward_imports(&imports) {
            found.push(format!("{name}: {} -> {} ({})", i.from, i.to, i.at));
        }
    }
    assert!(
        found.is_empty(),
        "modules importing their parent or the crate root (import from the module that \
         defines the item):\n{}",
        found.join("\n")
    );
}

#[test]
fn no_crate_imports_its_own_layer_or_above() {
    let workspace: Vec<&str> = LAYERS.iter().flat_map(|l| l.iter().map(|c| c.1)).collect();
    let mut wrong = Vec::new();
    for (layer, crates) in LAYERS.iter().enumerate() {
        for (dir, name) in *crates {
            let files = read_crate(&root().join(dir).join("src"));
            for used in crates_used(&files, &workspace) {
                let used_layer = LAYERS
                    .iter()
                    .position(|l| l.iter().any(|c| c.1 == used))
                    .expect("a workspace crate");
                if used_layer >= layer && used != *name {
                    wrong.push(format!(
                        "{name} (layer {layer}) imports {used} (layer {used_layer})"
                    ));
                }
            }
        }
    }
    assert!(wrong.is_empty(), "{}", wrong.join("\n"));
}
