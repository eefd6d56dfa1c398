//! Build script: lists every file under `src/sim/` for `store::sim_sources`, so
//! that the simulator's source hash (part of every cache key) covers the whole
//! simulator and a new file cannot escape it. Writes, into cargo's build output
//! folder (OUT_DIR), a slice of `(path relative to the package root, include_str!(file))` in
//! path order; dotfiles (editor leftovers) are skipped.

use std::path::{Path, PathBuf};

fn files_under(dir: &Path, out: &mut Vec<PathBuf>) {
    let entries = std::fs::read_dir(dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display()));
    for entry in entries {
        let path = entry.expect("directory entry").path();
        let hidden = path
            .file_name()
            .and_then(|n| n.to_str())
            .is_none_or(|n| n.starts_with('.'));
        if hidden {
            continue;
        }
        if path.is_dir() {
            files_under(&path, out);
        } else {
            out.push(path);
        }
    }
}

fn main() {
    let root = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").expect("CARGO_MANIFEST_DIR"));
    let sim = root.join("src/sim");
    println!("cargo:rerun-if-changed=build.rs");
    // A directory here makes cargo rerun the script when anything under it
    // changes, a file added or removed included.
    println!("cargo:rerun-if-changed=src/sim");
    let mut files = Vec::new();
    files_under(&sim, &mut files);
    let mut entries: Vec<(String, PathBuf)> = files
        .into_iter()
        .map(|p| {
            let rel = p.strip_prefix(&root).expect("under the package root");
            let parts: Vec<String> = rel
                .components()
                .map(|c| c.as_os_str().to_string_lossy().into_owned())
                .collect();
            (parts.join("/"), p)
        })
        .collect();
    entries.sort();
    let mut code = String::from("&[\n");
    for (rel, abs) in &entries {
        code.push_str(&format!(
            "    ({rel:?}, include_str!({:?})),\n",
            abs.display().to_string()
        ));
    }
    code.push_str("]\n");
    let out = PathBuf::from(std::env::var("OUT_DIR").expect("OUT_DIR")).join("sim_sources.rs");
    std::fs::write(&out, code).unwrap_or_else(|e| panic!("{}: {e}", out.display()));
}
