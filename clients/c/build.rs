//! Gives the shared library the soname `libikd_client.so`, so that programs linked with it by
//! full path (CMake's imported targets do) record that name, not the path of the build.
fn main() {
    println!("cargo:rustc-cdylib-link-arg=-Wl,-soname,libikd_client.so");
}
