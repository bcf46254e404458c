//! The robot profiles and scenarios built into the binary (see `build.rs`). They are written
//! out once, to a folder named after their content under the user's cache folder, because
//! every consumer reads files: a profile names its URDF by a relative path, and `ikd demo`
//! hands the robots folder and the scenario to the processes it starts.

use std::io;
use std::path::{Path, PathBuf};

mod data {
    include!(concat!(env!("OUT_DIR"), "/bundled.rs"));
}

/// The bundled robots folder (a copy of the source tree's `robots/`).
pub fn robots_dir() -> io::Result<PathBuf> {
    write_out("robots", data::ROBOTS)
}

/// The bundled scenarios folder (a copy of `clients/hydraulic-sim/scenarios/`).
pub fn scenarios_dir() -> io::Result<PathBuf> {
    write_out("scenarios", data::SCENARIOS)
}

/// `$IKD_CACHE_DIR`, else `$XDG_CACHE_HOME/ikd`, else `~/.cache/ikd`, else a folder in the
/// temporary directory.
fn cache_root() -> PathBuf {
    if let Some(dir) = std::env::var_os("IKD_CACHE_DIR") {
        return dir.into();
    }
    if let Some(dir) = std::env::var_os("XDG_CACHE_HOME") {
        return Path::new(&dir).join("ikd");
    }
    if let Some(home) = std::env::var_os("HOME") {
        return Path::new(&home).join(".cache/ikd");
    }
    std::env::temp_dir().join("ikd-cache")
}

/// FNV-1a over names and contents: a folder per content, so binaries of different builds
/// never read each other's files.
fn fingerprint(files: &[(&str, &str)]) -> u64 {
    let mut hash: u64 = 0xcbf2_9ce4_8422_2325;
    for (name, text) in files {
        for byte in name.bytes().chain([0]).chain(text.bytes()).chain([0]) {
            hash = (hash ^ u64::from(byte)).wrapping_mul(0x0100_0000_01b3);
        }
    }
    hash
}

/// Writes `files` below `<cache>/bundled-<version>-<fingerprint>/<kind>` unless a complete copy
/// is there, and returns that folder. The copy is made in a fresh folder and renamed into
/// place, so that processes starting at once never read a half-written one.
fn write_out(kind: &str, files: &[(&str, &str)]) -> io::Result<PathBuf> {
    let version = env!("CARGO_PKG_VERSION");
    let home = cache_root().join(format!("bundled-{version}-{:016x}", fingerprint(files)));
    let dir = home.join(kind);
    if dir.is_dir() {
        return Ok(dir);
    }
    std::fs::create_dir_all(&home)?;
    let staging = home.join(format!(".{kind}-{}", std::process::id()));
    for (name, text) in files {
        let path = staging.join(name);
        std::fs::create_dir_all(path.parent().expect("a file has a folder"))?;
        std::fs::write(&path, text)?;
    }
    match std::fs::rename(&staging, &dir) {
        Ok(()) => Ok(dir),
        // Another process put its copy there first: the same content.
        Err(_) if dir.is_dir() => {
            std::fs::remove_dir_all(&staging)?;
            Ok(dir)
        }
        Err(e) => Err(e),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_bundle_holds_every_profile_and_scenario_of_the_source_tree() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
        for (name, text) in data::ROBOTS {
            let source = std::fs::read_to_string(root.join("robots").join(name)).unwrap();
            assert_eq!(*text, source, "robots/{name}");
        }
        assert!(data::ROBOTS.iter().any(|(n, _)| *n == "tr400/profile.toml"));
        assert!(data::SCENARIOS
            .iter()
            .any(|(n, _)| *n == "tr400-paper.toml"));
    }

    #[test]
    fn the_fingerprint_changes_with_any_content() {
        let a = fingerprint(&[("a/profile.toml", "x")]);
        assert_ne!(a, fingerprint(&[("a/profile.toml", "y")]));
        assert_ne!(a, fingerprint(&[("b/profile.toml", "x")]));
        assert_eq!(a, fingerprint(&[("a/profile.toml", "x")]));
    }
}
