//! The built shared library exports every function the committed header declares, and the
//! header declares every `extern "C"` function of the source: a header or library that lost
//! a function fails here, before any C program links against it. (It also makes `cargo test`
//! build libikd_client.so and .a, which clients/cpp/run-tests.sh then reuses.)

use std::collections::BTreeSet;
use std::ffi::CString;
use std::path::PathBuf;

fn crate_file(path: &str) -> String {
    std::fs::read_to_string(PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(path)).unwrap()
}

/// The `ikd_…(` names declared in the header.
fn declared() -> BTreeSet<String> {
    let header = crate_file("include/ikd_client.h");
    header
        .lines()
        .filter(|l| !l.trim_start().starts_with("//") && !l.starts_with(' '))
        .filter_map(|l| {
            let open = l.find('(')?;
            let name = l[..open].rsplit([' ', '*']).next()?;
            name.starts_with("ikd_").then(|| name.to_string())
        })
        .collect()
}

/// The `extern "C" fn` names of the source.
fn defined() -> BTreeSet<String> {
    let source = crate_file("src/ffi.rs");
    source
        .lines()
        .filter_map(|l| l.split("extern \"C\" fn ").nth(1))
        .filter_map(|rest| rest.split('(').next())
        .map(str::to_string)
        .collect()
}

#[test]
fn the_header_and_the_library_agree() {
    let declared = declared();
    assert!(declared.len() >= 12, "{declared:?}");
    assert_eq!(
        declared,
        defined(),
        "header (left) against src/ffi.rs (right)"
    );
    // target/<profile>/deps/exports-… → target/<profile>/libikd_client.so
    let exe = std::env::current_exe().unwrap();
    let library = exe
        .parent()
        .unwrap()
        .parent()
        .unwrap()
        .join("libikd_client.so");
    assert!(library.is_file(), "{} is missing", library.display());
    let path = CString::new(library.to_str().unwrap()).unwrap();
    // SAFETY: loading the library runs no initialiser of ours; it stays loaded (no dlclose).
    let handle = unsafe { libc::dlopen(path.as_ptr(), libc::RTLD_NOW | libc::RTLD_LOCAL) };
    assert!(!handle.is_null(), "dlopen {}", library.display());
    for name in &declared {
        let symbol = CString::new(name.as_str()).unwrap();
        // SAFETY: a lookup only.
        let found = unsafe { libc::dlsym(handle, symbol.as_ptr()) };
        assert!(!found.is_null(), "{name} is not exported");
    }
}
