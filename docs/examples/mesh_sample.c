/* Meshes a board through the mortonmesh C ABI, prints what it got, and locates a point.
 *
 *   cargo build --release
 *   cc docs/examples/mesh_sample.c -Isrc/capi target/release/libmortonmesh.a \
 *      -lpthread -ldl -lm -o mesh_sample
 *   ./mesh_sample docs/examples/aioc_k1_fcu_100um.geojson
 */
#include <stdio.h>
#include <stdlib.h>

#include "mortonmesh.h"

int main(int argc, char **argv) {
    const char *path = argc > 1 ? argv[1] : "docs/examples/aioc_k1_fcu_100um.geojson";
    char err[512];
    mm_options opts = {MM_BALANCE_EDGE, 0}; /* 0 threads: all cores */
    mm_mesh *m = NULL;
    int rc = mm_mesh_file(path, &opts, &m, err, sizeof err);
    if (rc != MM_OK) {
        fprintf(stderr, "mortonmesh %s: error %d: %s\n", mm_version(), rc, err);
        return 1;
    }

    size_t nv = mm_mesh_vertex_count(m), nt = mm_mesh_triangle_count(m);
    size_t nb = mm_mesh_boundary_edge_count(m);
    const uint32_t *xy = mm_mesh_vertices(m);     /* x, y per vertex */
    const uint32_t *tri = mm_mesh_triangles(m);   /* 3 per triangle, counter-clockwise */
    const uint32_t *region = mm_mesh_regions(m);  /* material per triangle, 0 = substrate */
    const uint32_t *tags = mm_mesh_boundary_tags(m);
    printf("mortonmesh %s: U = %llu, %zu vertices, %zu triangles, %zu boundary edges, %zu features\n",
           mm_version(), (unsigned long long)mm_mesh_size(m), nv, nt, nb, mm_mesh_feature_count(m));

    size_t copper = 0, border = 0;
    for (size_t t = 0; t < nt; t++) copper += region[t] != 0;
    for (size_t e = 0; e < nb; e++) border += tags[e] == 0;
    printf("copper triangles: %zu, border edges: %zu\n", copper, border);

    /* The triangle under the middle of the board's bounding box, and a point outside. */
    uint32_t lo[2] = {UINT32_MAX, UINT32_MAX}, hi[2] = {0, 0};
    for (size_t v = 0; v < nv; v++)
        for (int k = 0; k < 2; k++) {
            if (xy[2 * v + k] < lo[k]) lo[k] = xy[2 * v + k];
            if (xy[2 * v + k] > hi[k]) hi[k] = xy[2 * v + k];
        }
    double x = (lo[0] + hi[0]) / 2.0 + 0.5, y = (lo[1] + hi[1]) / 2.0 + 0.25;
    int64_t t = mm_mesh_locate(m, x, y);
    if (t >= 0) {
        const uint32_t *v = tri + 3 * t;
        printf("locate(%.2f, %.2f) = triangle %lld, region %u, corners (%u,%u) (%u,%u) (%u,%u)\n", x, y,
               (long long)t, region[t], xy[2 * v[0]], xy[2 * v[0] + 1], xy[2 * v[1]],
               xy[2 * v[1] + 1], xy[2 * v[2]], xy[2 * v[2] + 1]);
    } else {
        printf("locate(%.2f, %.2f) = -1 (outside the board)\n", x, y);
    }
    printf("locate(-1, -1) = %lld\n", (long long)mm_mesh_locate(m, -1.0, -1.0));

    rc = mm_mesh_validate(m, err, sizeof err);
    printf("validate: %s\n", rc == MM_OK ? "ok" : err);
    mm_mesh_free(m);
    return rc == MM_OK ? 0 : 1;
}
