/*
 * mortonmesh.h: the C ABI of mortonmesh (quadtree meshes of board layouts).
 *
 * GENERATED from src/capi/mod.rs by cbindgen (tests/capi.rs); do not edit. To regenerate:
 *     MORTONMESH_BLESS=1 cargo test --release --test capi header
 *
 * Linking: the static library target/release/libmortonmesh.a (cc prog.c libmortonmesh.a
 * -lpthread -ldl -lm), or the shared one libmortonmesh.so (-lmortonmesh), both made by
 * `cargo build --release`.
 *
 * Ownership: a mesh made by mm_mesh_geojson, mm_mesh_file or mm_mesh_polygons belongs to the
 * caller, who frees it once with mm_mesh_free. The arrays and names its getters return are
 * owned by the mesh: read-only, valid until mm_mesh_free, never to be freed by the caller.
 * Inputs (text, paths, layouts) are only read during the call and may be freed right after.
 * mm_version returns a static string.
 *
 * Errors: every function that can fail returns MM_OK or an MM_ERR_* code and writes a
 * NUL-terminated message into err (at most err_len bytes including the NUL, cut at a UTF-8
 * character boundary; err may be NULL, or err_len 0, to get no message; on success it gets
 * the empty string). Input errors carry the command line's message, naming the feature,
 * polygon, ring, position or edge and the rule broken. NULL pointers, bad UTF-8 and bad
 * input are errors, never crashes; no Rust panic crosses this interface.
 *
 * Threads: each meshing call runs on all cores (mm_options.threads = 0) or on a pool of its
 * own with that many threads, and returns when done. A mesh is immutable: any number of
 * threads may call the getters, mm_mesh_locate, mm_mesh_write and mm_mesh_validate on it at
 * once; only mm_mesh_free must not overlap any other use of that mesh. Meshing calls may run
 * concurrently from several threads.
 *
 * Coordinates are grid units on Q = [0, U]^2 (U = mm_mesh_size), integers for vertices.
 */
