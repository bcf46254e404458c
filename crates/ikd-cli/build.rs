//! Builds the robot profiles (`robots/`) and the simulator's scenarios into the binary, so an
//! installed `ikd` (`cargo install --path crates/ikd-cli`) has them wherever it runs. Every
//! file below the two folders is listed in `$OUT_DIR/bundled.rs` with `include_str!`, so a
//! profile added to `robots/` is bundled without touching code.

use std::path::{Path, PathBuf};

fn main() {
    let root = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").unwrap()).join("../..");
    let mut out = String::new();
    for (name, dir) in [
        ("ROBOTS", root.join("robots")),
        ("SCENARIOS", root.join("clients/hydraulic-sim/scenarios")),
    ] {
        println!("cargo:rerun-if-changed={}", dir.display());
        let mut files = Vec::new();
        collect(&dir, &dir, &mut files);
        files.sort();
        out.push_str(&format!("pub const {name}: &[(&str, &str)] = &[\n"));
        for (relative, absolute) in files {
            out.push_str(&format!(
                "    ({relative:?}, include_str!({absolute:?})),\n"
            ));
        }
        out.push_str("];\n");
    }
    let target = PathBuf::from(std::env::var("OUT_DIR").unwrap()).join("bundled.rs");
    std::fs::write(target, out).unwrap();
}

/// Every file below `dir` as (path relative to `top` with `/` separators, absolute path).
fn collect(top: &Path, dir: &Path, files: &mut Vec<(String, String)>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            collect(top, &path, files);
        } else {
            let relative = path.strip_prefix(top).unwrap();
            let parts: Vec<_> = relative.iter().map(|p| p.to_string_lossy()).collect();
            let absolute = path.canonicalize().unwrap();
            files.push((parts.join("/"), absolute.display().to_string()));
        }
    }
}
