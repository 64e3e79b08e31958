//! Compiles the C++ side of the cxx bridge against the system's liboctomap.

use std::process;

const MINIMUM_OCTOMAP_VERSION: &str = "1.9";

fn main() {
    let octomap = match pkg_config::Config::new().atleast_version(MINIMUM_OCTOMAP_VERSION).probe("octomap") {
        Ok(library) => library,
        Err(error) => {
            // A panic would bury this under a backtrace; a plain message tells the
            // reader what to install.
            eprintln!(
                "error: octomap-bridge needs liboctomap >= {MINIMUM_OCTOMAP_VERSION} found through \
                 pkg-config (install liboctomap-dev and pkg-config, e.g. \
                 `apt-get install liboctomap-dev pkg-config`).\n\npkg-config said: {error}"
            );
            process::exit(1);
        }
    };

    let mut build = cxx_build::bridge("src/ffi.rs");
    build
        .file("src/octree_shim.cc")
        .std("c++17")
        // The shim instantiates liboctomap's header templates (ray casting, iterators,
        // file readers); unoptimised they run many times slower than OctoMap really does.
        .opt_level(2)
        // liboctomap's own headers trigger these; they are not ours to fix.
        .flag_if_supported("-Wno-deprecated-copy")
        .flag_if_supported("-Wno-unused-parameter");
    for include_path in &octomap.include_paths {
        build.include(include_path);
    }
    build.compile("octomap_bridge");

    println!("cargo:rerun-if-changed=src/ffi.rs");
    println!("cargo:rerun-if-changed=src/octree_shim.cc");
    println!("cargo:rerun-if-changed=include/octree_shim.h");
}
