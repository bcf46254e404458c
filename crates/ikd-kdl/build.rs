//! Compiles the C++ shim against Orocos KDL where the library and its headers are installed
//! (Debian: liborocos-kdl-dev, found through pkg-config's `orocos_kdl`), and sets `cfg(kdl)`.
//! Elsewhere it compiles nothing and the crate reports KDL as absent at run time, so the
//! workspace builds on machines without KDL.

use std::process::Command;

fn main() {
    println!("cargo::rustc-check-cfg=cfg(kdl)");
    println!("cargo::rerun-if-changed=shim/kdl_shim.cpp");
    println!("cargo::rerun-if-env-changed=PKG_CONFIG_PATH");
    let Some(flags) = pkg_config(&["--cflags", "--libs", "orocos_kdl"]) else {
        println!(
            "cargo::warning=Orocos KDL not found (pkg-config orocos_kdl): the KDL peer is left out"
        );
        return;
    };
    let mut build = cc::Build::new();
    build
        .cpp(true)
        .std("c++17")
        .file("shim/kdl_shim.cpp")
        .opt_level(2);
    for flag in flags.split_whitespace() {
        if let Some(dir) = flag.strip_prefix("-I") {
            build.include(dir);
        } else if let Some(dir) = flag.strip_prefix("-L") {
            println!("cargo::rustc-link-search=native={dir}");
        } else if let Some(lib) = flag.strip_prefix("-l") {
            println!("cargo::rustc-link-lib={lib}");
        }
    }
    build.compile("ikd_kdl_shim");
    println!("cargo::rustc-cfg=kdl");
}

/// pkg-config's answer, or `None` if it is not installed or does not know the package.
fn pkg_config(args: &[&str]) -> Option<String> {
    let output = Command::new("pkg-config").args(args).output().ok()?;
    output
        .status
        .success()
        .then(|| String::from_utf8_lossy(&output.stdout).into_owned())
}
