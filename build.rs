//! Embeds an rpath to libtorch (from `LIBTORCH`, set by `.cargo/config.toml`) so that
//! every binary, test and benchmark of the package finds `libtorch_cpu.so` at run time
//! without the user exporting `LD_LIBRARY_PATH`.
fn main() {
    println!("cargo:rerun-if-env-changed=LIBTORCH");
    if let Ok(libtorch) = std::env::var("LIBTORCH") {
        let lib = std::path::Path::new(&libtorch).join("lib");
        let lib = lib.canonicalize().unwrap_or(lib);
        println!("cargo:rustc-link-arg=-Wl,-rpath,{}", lib.display());
    }
}
