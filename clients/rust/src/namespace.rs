//! Private iceoryx2 namespaces. Services are found by name within a namespace (a file prefix
//! plus a root directory); giving a group of processes its own namespace keeps them from
//! seeing, or colliding with, any other ikd server on the machine. The tests run every case
//! in one.

use iceoryx2::config::Config;
use iceoryx2::prelude::*;
use std::path::{Path as StdPath, PathBuf};
use std::sync::atomic::{AtomicU32, Ordering};

/// Where iceoryx2 keeps shared-memory segments on Linux.
const SHM_DIR: &str = "/dev/shm";

/// Environment variable naming the iceoryx2 config file of ikd programs (`--iceoryx-config`
/// takes precedence).
pub const ICEORYX_CONFIG_ENV: &str = "IKD_ICEORYX_CONFIG";

/// The iceoryx2 config from `path`, else from the file `$IKD_ICEORYX_CONFIG` names, else
/// `None` (iceoryx2's own lookup: `config/iceoryx2.toml`, the user and system folders).
pub fn iceoryx_config(path: Option<&StdPath>) -> std::io::Result<Option<Config>> {
    let from_env = std::env::var_os(ICEORYX_CONFIG_ENV).map(PathBuf::from);
    let Some(path) = path.map(StdPath::to_path_buf).or(from_env) else {
        return Ok(None);
    };
    let fail = |why: String| {
        std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            format!("iceoryx2 config {}: {why}", path.display()),
        )
    };
    let text = path
        .to_str()
        .ok_or_else(|| fail("the path is not UTF-8".into()))?;
    let file = FilePath::new(text.as_bytes()).map_err(|e| fail(format!("{e:?}")))?;
    Config::from_file(&file)
        .map(Some)
        .map_err(|e| fail(format!("{e:?}")))
}

/// Where private namespaces put their root directory: `/dev/shm` where it is a writable
/// folder (tmpfs), else the system temp folder. iceoryx2 writes and fsyncs a file in the root
/// for every service it opens and every port it creates; on a disk-backed /tmp that costs
/// 0.4–4 ms each on a loaded 2-vCPU VM, and a 64-instance server opens hundreds.
fn namespace_parent() -> PathBuf {
    let shm = PathBuf::from(SHM_DIR);
    let writable = std::fs::metadata(&shm).is_ok_and(|m| m.is_dir() && !m.permissions().readonly());
    if writable {
        shm
    } else {
        std::env::temp_dir()
    }
}

/// A namespace with a unique prefix and its own root directory under `/dev/shm` (or the
/// system temp folder),
/// described by a config file there (for other processes: `--iceoryx-config`). Dropping it
/// removes the directory and every shared-memory segment with its prefix.
#[derive(Debug)]
pub struct Namespace {
    prefix: String,
    root: PathBuf,
    config_file: PathBuf,
    config: Config,
}

impl Namespace {
    /// A namespace named after `label`, this process and a counter.
    pub fn unique(label: &str) -> std::io::Result<Self> {
        Self::create(label, true)
    }

    /// [`Namespace::unique`] whose processes skip iceoryx2's dead-node scans when they create
    /// a node or open a service (an explicit `try_cleanup_dead_nodes`, as the server's cleanup
    /// thread makes, still cleans). Each scan visits every node of the namespace, so with 64
    /// instances and their clients, connecting costs most of a short run with them (a quick
    /// 64-instance bench level: 4.4 s with scans, 2.3 s without, debug build, 2-vCPU EPYC VM,
    /// 2026-12-18). For namespaces whose every process is started and reaped
    /// by one owner (the benchmark), where no process is left dead for a later one to trip on.
    pub fn unique_without_scans(label: &str) -> std::io::Result<Self> {
        Self::create(label, false)
    }

    fn create(label: &str, scans: bool) -> std::io::Result<Self> {
        static NEXT: AtomicU32 = AtomicU32::new(0);
        let id = format!(
            "{label}{}x{}",
            std::process::id(),
            NEXT.fetch_add(1, Ordering::Relaxed)
        );
        let prefix = format!("{id}_");
        let root = namespace_parent().join(&id);
        std::fs::create_dir_all(&root)?;
        let root_text = format!("{}/", root.display());
        let config_file = root.join("iceoryx2.toml");
        std::fs::write(
            &config_file,
            format!(
                "[global]\nroot-path = \"{root_text}\"\nprefix = \"{prefix}\"\n\
                 [global.service]\ncleanup-dead-nodes-on-open = {scans}\n\
                 [global.node]\ncleanup-dead-nodes-on-creation = {scans}\n\
                 cleanup-dead-nodes-on-destruction = {scans}\n"
            ),
        )?;
        let invalid = |what| std::io::Error::new(std::io::ErrorKind::InvalidInput, what);
        let mut config = Config::default();
        config.global.prefix = FileName::new(prefix.as_bytes())
            .map_err(|_| invalid("prefix is not a valid file name"))?;
        config.global.service.cleanup_dead_nodes_on_open = scans;
        config.global.node.cleanup_dead_nodes_on_creation = scans;
        config.global.node.cleanup_dead_nodes_on_destruction = scans;
        config.global.set_root_path(
            &Path::new(root_text.as_bytes()).map_err(|_| invalid("root is not a valid path"))?,
        );
        Ok(Self {
            prefix,
            root,
            config_file,
            config,
        })
    }

    pub fn config(&self) -> &Config {
        &self.config
    }

    /// The iceoryx2 config file selecting this namespace.
    pub fn config_file(&self) -> &StdPath {
        &self.config_file
    }

    pub fn prefix(&self) -> &str {
        &self.prefix
    }

    /// The namespace's root directory: also a place for files that should go with it.
    pub fn dir(&self) -> &StdPath {
        &self.root
    }
}

impl Drop for Namespace {
    fn drop(&mut self) {
        if let Ok(entries) = std::fs::read_dir(SHM_DIR) {
            for entry in entries.flatten() {
                if entry
                    .file_name()
                    .to_string_lossy()
                    .starts_with(&self.prefix)
                {
                    let _ = std::fs::remove_file(entry.path());
                }
            }
        }
        let _ = std::fs::remove_dir_all(&self.root);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_config_file_and_the_config_agree() {
        let without = Namespace::unique_without_scans("ikdns").unwrap();
        let path = FilePath::new(without.config_file().to_str().unwrap().as_bytes()).unwrap();
        let loaded = Config::from_file(&path).unwrap();
        assert_eq!(&loaded, without.config());
        assert!(!loaded.global.service.cleanup_dead_nodes_on_open);
        let ns = Namespace::unique("ikdns").unwrap();
        let path = FilePath::new(ns.config_file().to_str().unwrap().as_bytes()).unwrap();
        let loaded = Config::from_file(&path).unwrap();
        assert_eq!(&loaded, ns.config());
        let via_loader = iceoryx_config(Some(ns.config_file())).unwrap().unwrap();
        assert_eq!(&via_loader, ns.config());
        assert!(iceoryx_config(Some(StdPath::new("/nonexistent/iceoryx2.toml"))).is_err());
        let root = ns.root.clone();
        drop(ns);
        assert!(!root.exists());
    }
}
