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

#ifndef MORTONMESH_H
#define MORTONMESH_H

#include <stddef.h>
#include <stdint.h>

/**
 * Success.
 */
#define MM_OK 0

/**
 * A bug or an environment failure (a thread pool that cannot start); the message says which.
 */
#define MM_ERR_INTERNAL 1

/**
 * The input is not a valid layout (the message is the command line's), or is too large.
 */
#define MM_ERR_INPUT 2

/**
 * A bad argument: a NULL pointer, a bad option, offsets that do not fit, an unknown file
 * extension.
 */
#define MM_ERR_USAGE 3

/**
 * A file could not be read or written.
 */
#define MM_ERR_IO 4

/**
 * `mm_options.balance`: edge balance (the book's, the default).
 */
#define MM_BALANCE_EDGE 0

/**
 * `mm_options.balance`: edge and corner balance.
 */
#define MM_BALANCE_CORNER 1

/**
 * A mesh and the layout it was made from. Opaque; made by `mm_mesh_geojson`, `mm_mesh_file`,
 * `mm_mesh_kicad_file` or `mm_mesh_polygons`, freed by `mm_mesh_free`.
 */
typedef struct mm_mesh mm_mesh;

/**
 * How to mesh. A NULL `const mm_options *` means `{MM_BALANCE_EDGE, 0}`.
 */
typedef struct mm_options {
  /**
   * `MM_BALANCE_EDGE` or `MM_BALANCE_CORNER`.
   */
  int balance;
  /**
   * Worker threads; 0 = all cores.
   */
  unsigned int threads;
} mm_options;

/**
 * Polygons with holes as flat arrays (a feature's geometry, or the mesh domain).
 *
 * Polygon `p` (`0 <= p < polygon_count`) has the rings `polygon_starts[p] .. polygon_starts[p + 1]`
 * (so `polygon_starts` has `polygon_count + 1` entries): its outer ring first, then its holes.
 * Ring `r` has the points `ring_starts[r] .. ring_starts[r + 1]`, and point `k` is
 * `(points[2k], points[2k + 1])`. Rings may be open or closed (last point equal to the first).
 * Offsets must not decrease; the arrays must be as long as the offsets say.
 *
 * For example, one 10 × 10 square with a 2 × 2 square hole:
 * ```c
 * size_t polygon_starts[] = {0, 2};   // polygon 0: rings 0 and 1
 * size_t ring_starts[] = {0, 4, 8};   // ring 0: points 0..4, ring 1: points 4..8
 * int64_t points[] = {0, 0, 10, 0, 10, 10, 0, 10,  4, 4, 6, 4, 6, 6, 4, 6};
 * mm_rings square = {1, polygon_starts, ring_starts, points};
 * ```
 */
typedef struct mm_rings {
  /**
   * Number of polygons.
   */
  size_t polygon_count;
  /**
   * `polygon_count + 1` indices into the rings.
   */
  const size_t *polygon_starts;
  /**
   * One more entry than there are rings: indices into the points.
   */
  const size_t *ring_starts;
  /**
   * x, y per point, in grid units.
   */
  const int64_t *points;
} mm_rings;

/**
 * One feature of an `mm_layout`.
 */
typedef struct mm_feature {
  /**
   * NUL-terminated UTF-8 name; NULL is the empty name.
   */
  const char *name;
  /**
   * The material, >= 1; 0 means the feature's 1-based index (as a GeoJSON feature without
   * `material`).
   */
  uint32_t material;
  /**
   * Its polygons.
   */
  struct mm_rings polygons;
} mm_feature;

/**
 * A layout as arrays, the input of `mm_mesh_polygons`: the same content as a GeoJSON input
 * file, checked by the same rules with the same messages.
 */
typedef struct mm_layout {
  /**
   * U, the side of the square Q = [0, U]², a power of two.
   */
  uint64_t size;
  /**
   * Number of features.
   */
  size_t feature_count;
  /**
   * `feature_count` features (may be NULL when there are none).
   */
  const struct mm_feature *features;
  /**
   * The mesh domain (the board outline), or NULL to mesh all of Q.
   */
  const struct mm_rings *domain;
} mm_layout;

#ifdef __cplusplus
extern "C" {
#endif // __cplusplus

/**
 * The version of the library, e.g. `"0.1.0"` (a static string; do not free).
 */
const char *mm_version(void);

/**
 * Parses and validates a GeoJSON layout (the command line's input format, `len` bytes of
 * UTF-8 at `text`, no NUL needed) and meshes it. On success `*out` is a new mesh (free it
 * with `mm_mesh_free`); on failure `*out` is NULL and the code says why: `MM_ERR_INPUT` for
 * a bad layout, with the message the command line prints after the file name.
 *
 * # Safety
 * `text` points to `len` readable bytes (or is NULL with `len` 0); `opts` is NULL or valid;
 * `out` is a writable `mm_mesh **`; `err` is NULL or has `err_len` writable bytes.
 */
int mm_mesh_geojson(const char *text,
                    size_t len,
                    const struct mm_options *opts,
                    struct mm_mesh **out,
                    char *err,
                    size_t err_len);

/**
 * Reads, validates and meshes a GeoJSON file (`path` NUL-terminated). Errors as
 * `mm_mesh_geojson`, messages prefixed with the file name as the command line prints them;
 * `MM_ERR_IO` if the file cannot be read.
 *
 * # Safety
 * `path` is NULL or NUL-terminated; otherwise as `mm_mesh_geojson`.
 */
int mm_mesh_file(const char *path,
                 const struct mm_options *opts,
                 struct mm_mesh **out,
                 char *err,
                 size_t err_len);

/**
 * Imports one copper layer of a KiCad board file (`.kicad_pcb`, KiCad 4 to 10) and meshes it
 * on the board outline, as `mortonmesh mesh BOARD --layer LAYER` does: `layer` as `"F.Cu"`,
 * `grid_nm` the grid pitch in nanometres (one layout unit; 0 = 25 000, i.e. 25 µm), `nets`
 * NULL (all copper) or a NULL-terminated array of net names to keep (`*` matches any
 * characters). The mesh's border edges (tag 0) are the board's edge. Errors as
 * `mm_mesh_file`, with the command line's messages (an unknown layer names the board's
 * copper layers). On success the import summary the command line prints (nets merged,
 * shapes approximated, copper left out) goes to `summary` as `err` gets messages (cut to
 * `summary_len - 1` bytes; nothing if NULL); on failure it is left as it is.
 *
 * # Safety
 * `path` and `layer` are NULL or NUL-terminated; `nets` is NULL or a NULL-terminated array
 * of NUL-terminated strings; `summary` is NULL or has `summary_len` writable bytes;
 * otherwise as `mm_mesh_geojson`.
 */
int mm_mesh_kicad_file(const char *path,
                       const char *layer,
                       uint64_t grid_nm,
                       const char *const *nets,
                       const struct mm_options *opts,
                       struct mm_mesh **out,
                       char *summary,
                       size_t summary_len,
                       char *err,
                       size_t err_len);

/**
 * Validates and meshes a layout given as arrays (no JSON). The rules, error codes and
 * messages are those of `mm_mesh_geojson` for the same layout written as GeoJSON (each
 * feature a MultiPolygon, rings closed); `MM_ERR_USAGE` for NULL arrays or decreasing
 * offsets.
 *
 * # Safety
 * `layout` is NULL or points to an `mm_layout` whose arrays are as long as its counts and
 * offsets say, names NULL or NUL-terminated; otherwise as `mm_mesh_geojson`.
 */
int mm_mesh_polygons(const struct mm_layout *layout,
                     const struct mm_options *opts,
                     struct mm_mesh **out,
                     char *err,
                     size_t err_len);

/**
 * U, the side of the square Q = [0, U]² (grid units).
 * NULL `m` gives 0.
 *
 * # Safety
 * `m` is NULL or a live mesh from this library.
 */
uint64_t mm_mesh_size(const struct mm_mesh *m);

/**
 * Number of vertices.
 * NULL `m` gives 0.
 *
 * # Safety
 * `m` is NULL or a live mesh from this library.
 */
size_t mm_mesh_vertex_count(const struct mm_mesh *m);

/**
 * `2 * mm_mesh_vertex_count` coordinates: x, y per vertex (grid units). Valid until
 * `mm_mesh_free`.
 * NULL `m` gives NULL.
 *
 * # Safety
 * `m` is NULL or a live mesh from this library.
 */
const uint32_t *mm_mesh_vertices(const struct mm_mesh *m);

/**
 * Number of triangles.
 * NULL `m` gives 0.
 *
 * # Safety
 * `m` is NULL or a live mesh from this library.
 */
size_t mm_mesh_triangle_count(const struct mm_mesh *m);

/**
 * `3 * mm_mesh_triangle_count` vertex indices, counter-clockwise per triangle.
 * NULL `m` gives NULL.
 *
 * # Safety
 * `m` is NULL or a live mesh from this library.
 */
const uint32_t *mm_mesh_triangles(const struct mm_mesh *m);

/**
 * `mm_mesh_triangle_count` region tags: the material of the feature holding the
 * triangle, 0 outside every feature.
 * NULL `m` gives NULL.
 *
 * # Safety
 * `m` is NULL or a live mesh from this library.
 */
const uint32_t *mm_mesh_regions(const struct mm_mesh *m);

/**
 * Number of boundary edges.
 * NULL `m` gives 0.
 *
 * # Safety
 * `m` is NULL or a live mesh from this library.
 */
size_t mm_mesh_boundary_edge_count(const struct mm_mesh *m);

/**
 * `2 * mm_mesh_boundary_edge_count` vertex indices.
 * NULL `m` gives NULL.
 *
 * # Safety
 * `m` is NULL or a live mesh from this library.
 */
const uint32_t *mm_mesh_boundary_edges(const struct mm_mesh *m);

/**
 * `mm_mesh_boundary_edge_count` tags: 0 for the border (of Q, or of the mesh domain), and
 * `feature + 1` for an edge of feature `feature` (0-based, as in `mm_mesh_feature_name`).
 * NULL `m` gives NULL.
 *
 * # Safety
 * `m` is NULL or a live mesh from this library.
 */
const uint32_t *mm_mesh_boundary_tags(const struct mm_mesh *m);

/**
 * Number of features of the layout.
 * NULL `m` gives 0.
 *
 * # Safety
 * `m` is NULL or a live mesh from this library.
 */
size_t mm_mesh_feature_count(const struct mm_mesh *m);

/**
 * The name of feature `i` (NUL-terminated UTF-8, valid until `mm_mesh_free`), or NULL if `m`
 * is NULL or `i` is out of range.
 *
 * # Safety
 * `m` is NULL or a live mesh from this library.
 */
const char *mm_mesh_feature_name(const struct mm_mesh *m, size_t i);

/**
 * The material of feature `i` (its region tag), or 0 if `m` is NULL or `i` is out of range.
 *
 * # Safety
 * `m` is NULL or a live mesh from this library.
 */
uint32_t mm_mesh_feature_material(const struct mm_mesh *m, size_t i);

/**
 * The index of the triangle holding the point (x, y) (grid units), or -1 if it lies in none
 * (outside Q or the mesh domain, NaN, or `m` NULL). A point on an edge or vertex shared by
 * several triangles gets the lowest-indexed one. O(log n).
 *
 * # Safety
 * `m` is NULL or a live mesh from this library.
 */
int64_t mm_mesh_locate(const struct mm_mesh *m, double x, double y);

/**
 * `mm_mesh_locate` for `n` points (`xy`: x, y per point) into `out` (`n` entries), in
 * parallel on all cores. `MM_ERR_USAGE` for NULL pointers (when `n` > 0).
 *
 * # Safety
 * `m` is NULL or live; `xy` has `2 n` readable doubles; `out` has `n` writable entries.
 */
int mm_mesh_locate_many(const struct mm_mesh *m, const double *xy, size_t n, int64_t *out);

/**
 * Writes the mesh to `path` (NUL-terminated), the format chosen by the extension: `.msh`
 * (Gmsh MSH 4.1; binary if `binary` is non-zero), `.vtu` (VTK XML, raw appended binary) or
 * `.svg`. Atomic: the file is complete or untouched. `MM_ERR_USAGE` for an unknown
 * extension, `MM_ERR_IO` if writing fails.
 *
 * # Safety
 * `m` is NULL or live; `path` NULL or NUL-terminated; `err` NULL or `err_len` bytes.
 */
int mm_mesh_write(const struct mm_mesh *m, const char *path, int binary, char *err, size_t err_len);

/**
 * Checks the mesh exactly (conforming, 45°/90°, regions and boundaries right): `MM_OK`, or
 * `MM_ERR_INTERNAL` with what is wrong (a bug).
 *
 * # Safety
 * `m` is NULL or live; `err` NULL or `err_len` bytes.
 */
int mm_mesh_validate(const struct mm_mesh *m, char *err, size_t err_len);

/**
 * Frees a mesh (NULL is ignored). Its arrays and names are invalid afterwards.
 *
 * # Safety
 * `m` is NULL or a mesh from this library not freed yet, and no other thread uses it.
 */
void mm_mesh_free(struct mm_mesh *m);

#ifdef __cplusplus
}  // extern "C"
#endif  // __cplusplus

#endif  /* MORTONMESH_H */
