//! Link settings of the FMU binary that depend on the target: on macOS the
//! dylib's install name is `@rpath/isolator_fmu.dylib` instead of the build
//! folder's path (which would put a machine path into the binary and into
//! every archive). One binary serves the four FMUs, each of which carries
//! it under its own `binaries/darwin64/<modelIdentifier>.dylib`; an importer
//! loads it by that path, so the install name is only its identity.

fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    if std::env::var("CARGO_CFG_TARGET_OS").unwrap_or_default() == "macos" {
        println!("cargo:rustc-cdylib-link-arg=-Wl,-install_name,@rpath/isolator_fmu.dylib");
    }
}
