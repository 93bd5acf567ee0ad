//! Compiles `proto/gdamp.proto`, the one source of the log schema, with a pure-Rust protobuf
//! compiler (no `protoc` on the machine): the prost structs of `messages.rs` and the descriptor
//! every log embeds come from it.

use std::path::PathBuf;

use prost::Message as _;

fn main() {
    let proto = "proto/gdamp.proto";
    println!("cargo:rerun-if-changed={proto}");
    let out = PathBuf::from(std::env::var_os("OUT_DIR").expect("cargo sets OUT_DIR"));

    let fds = match protox::compile([proto], ["proto"]) {
        Ok(fds) => fds,
        Err(e) => panic!("{proto} does not compile: {e:?}"),
    };

    // The embedded schema carries no comments: they would add kilobytes to every channel's
    // schema record and readers do not use them.
    let mut embedded = fds.clone();
    for file in &mut embedded.file {
        file.source_code_info = None;
    }
    std::fs::write(out.join("gdamp.fds"), embedded.encode_to_vec())
        .expect("write OUT_DIR/gdamp.fds");

    prost_build::Config::new()
        // Snapshot maps in a fixed order, so a snapshot encodes the same bytes every time.
        .btree_map(["."])
        .compile_fds(fds)
        .expect("generate the prost structs of gdamp.proto");
}
