//! Link settings of the FMU binary that depend on the target: on macOS the
//! dylib's install name is `@rpath/<modelIdentifier>.dylib`, the name it
//! has inside the FMU, instead of the build folder's path (which would put
//! a machine path into the binary and into every archive).

fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    let os = std::env::var("CARGO_CFG_TARGET_OS").unwrap_or_default();
    if os == "macos" {
        let on = |f: &str| std::env::var_os(format!("CARGO_FEATURE_{f}")).is_some();
        let id = if on("MOUNT") {
            "IsolatorMount"
        } else if on("SOURCE") {
            "RigidSource"
        } else if on("PLATE") {
            "PlateFoundation"
        } else {
            "MultiDimIsolator"
        };
        println!("cargo:rustc-cdylib-link-arg=-Wl,-install_name,@rpath/{id}.dylib");
    }
}
