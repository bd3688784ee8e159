/* Every error path of the C ABI: codes, messages, and no crash. Run by tests/capi.rs with a
 * directory holding bad_size.geojson and skew.geojson, and a KiCad board; prints the messages
 * it got as "FILE name: msg", "TEXT name: msg", "POLY name: msg" and "KICAD layer: msg" lines,
 * and the KiCad board's meshes' sizes as "KICAD layer nets: V T B", for the Rust side to
 * compare with the command line's and the Rust API's, and "ok N checks" at the end (exit 1 on
 * the first failed check). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "mortonmesh.h"

static int checks = 0;
#define CHECK(cond)                                                                    \
    do {                                                                               \
        checks++;                                                                      \
        if (!(cond)) {                                                                 \
            fprintf(stderr, "FAILED at line %d: %s (err: %s)\n", __LINE__, #cond, err); \
            exit(1);                                                                   \
        }                                                                              \
    } while (0)

static char err[1024];

static char *slurp(const char *path, size_t *len) {
    FILE *f = fopen(path, "rb");
    if (!f) { fprintf(stderr, "cannot open %s\n", path); exit(1); }
    fseek(f, 0, SEEK_END);
    long n = ftell(f);
    fseek(f, 0, SEEK_SET);
    char *s = malloc(n + 1);
    *len = fread(s, 1, n, f);
    fclose(f);
    return s;
}

static void file_and_text(const char *dir, const char *name) {
    char path[4096];
    snprintf(path, sizeof path, "%s/%s", dir, name);
    mm_mesh *m = (mm_mesh *)1;
    CHECK(mm_mesh_file(path, NULL, &m, err, sizeof err) == MM_ERR_INPUT && m == NULL);
    printf("FILE %s: %s\n", name, err);
    size_t len;
    char *text = slurp(path, &len);
    m = (mm_mesh *)1;
    CHECK(mm_mesh_geojson(text, len, NULL, &m, err, sizeof err) == MM_ERR_INPUT && m == NULL);
    printf("TEXT %s: %s\n", name, err);
    free(text);
}

int main(int argc, char **argv) {
    if (argc < 3) return 2;
    const char *dir = argv[1];
    const char *kicad = argv[2];
    mm_mesh *m = NULL;
    const char *good = "{\"type\":\"FeatureCollection\",\"size\":16,\"features\":[{\"type\":\"Feature\","
                       "\"properties\":{\"name\":\"pad\"},\"geometry\":{\"type\":\"Polygon\","
                       "\"coordinates\":[[[2,2],[6,2],[6,4],[2,4],[2,2]]]}}]}";

    /* NULL pointers. */
    CHECK(mm_mesh_geojson(NULL, 5, NULL, &m, err, sizeof err) == MM_ERR_USAGE);
    CHECK(strcmp(err, "text is NULL") == 0);
    CHECK(mm_mesh_geojson(good, strlen(good), NULL, NULL, err, sizeof err) == MM_ERR_USAGE);
    CHECK(strcmp(err, "out is NULL") == 0);
    CHECK(mm_mesh_file(NULL, NULL, &m, err, sizeof err) == MM_ERR_USAGE && m == NULL);
    CHECK(mm_mesh_polygons(NULL, NULL, &m, err, sizeof err) == MM_ERR_USAGE);
    CHECK(mm_mesh_geojson(NULL, 0, NULL, &m, err, sizeof err) == MM_ERR_INPUT); /* empty text */
    CHECK(mm_mesh_vertex_count(NULL) == 0 && mm_mesh_vertices(NULL) == NULL);
    CHECK(mm_mesh_triangle_count(NULL) == 0 && mm_mesh_triangles(NULL) == NULL);
    CHECK(mm_mesh_regions(NULL) == NULL && mm_mesh_boundary_edges(NULL) == NULL);
    CHECK(mm_mesh_boundary_edge_count(NULL) == 0 && mm_mesh_boundary_tags(NULL) == NULL);
    CHECK(mm_mesh_size(NULL) == 0 && mm_mesh_feature_count(NULL) == 0);
    CHECK(mm_mesh_feature_name(NULL, 0) == NULL && mm_mesh_feature_material(NULL, 0) == 0);
    CHECK(mm_mesh_locate(NULL, 1.0, 1.0) == -1);
    CHECK(mm_mesh_write(NULL, "x.msh", 0, err, sizeof err) == MM_ERR_USAGE);
    CHECK(mm_mesh_validate(NULL, err, sizeof err) == MM_ERR_USAGE);
    CHECK(mm_mesh_locate_many(NULL, NULL, 0, NULL) == MM_ERR_USAGE);
    mm_mesh_free(NULL);

    /* err may be NULL; messages are cut to err_len. */
    CHECK(mm_mesh_geojson("{", 1, NULL, &m, NULL, 0) == MM_ERR_INPUT);
    char small[8];
    CHECK(mm_mesh_geojson("{", 1, NULL, &m, small, sizeof small) == MM_ERR_INPUT);
    CHECK(strlen(small) == 7 && strncmp(small, "malform", 7) == 0);

    /* Bad UTF-8, bad options. */
    CHECK(mm_mesh_geojson("{\"a\xff\":1}", 8, NULL, &m, err, sizeof err) == MM_ERR_INPUT);
    CHECK(strstr(err, "not UTF-8 text: invalid byte at byte 3") != NULL);
    mm_options bad = {7, 0};
    CHECK(mm_mesh_geojson(good, strlen(good), &bad, &m, err, sizeof err) == MM_ERR_USAGE);
    CHECK(strstr(err, "mm_options.balance is 7") != NULL);

    /* Files: missing, bad input (messages compared with the CLI's by the Rust side). */
    CHECK(mm_mesh_file("/nonexistent/board.geojson", NULL, &m, err, sizeof err) == MM_ERR_IO);
    file_and_text(dir, "bad_size.geojson");
    file_and_text(dir, "skew.geojson");

    /* Arrays: the skew feature of skew.geojson, then bad arrays. */
    size_t pstarts[] = {0, 1}, rstarts[] = {0, 3};
    int64_t pts[] = {0, 0, 3, 1, 0, 4};
    mm_feature f = {"skew", 1, {1, pstarts, rstarts, pts}};
    mm_layout layout = {16, 1, &f, NULL};
    CHECK(mm_mesh_polygons(&layout, NULL, &m, err, sizeof err) == MM_ERR_INPUT && m == NULL);
    printf("POLY skew.geojson: %s\n", err);
    mm_layout nofeat = {16, 1, NULL, NULL};
    CHECK(mm_mesh_polygons(&nofeat, NULL, &m, err, sizeof err) == MM_ERR_USAGE);
    size_t down[] = {0, 3, 2};
    mm_feature fd = {"down", 1, {2, pstarts, down, pts}};
    size_t p2[] = {0, 1, 2};
    fd.polygons.polygon_starts = p2;
    mm_layout ld = {16, 1, &fd, NULL};
    CHECK(mm_mesh_polygons(&ld, NULL, &m, err, sizeof err) == MM_ERR_USAGE);
    CHECK(strstr(err, "must not decrease") != NULL);
    mm_feature fn = {"pts", 1, {1, pstarts, rstarts, NULL}};
    mm_layout ln = {16, 1, &fn, NULL};
    CHECK(mm_mesh_polygons(&ln, NULL, &m, err, sizeof err) == MM_ERR_USAGE);
    mm_feature fu = {"bad\xff", 1, {1, pstarts, rstarts, pts}};
    mm_layout lu = {16, 1, &fu, NULL};
    CHECK(mm_mesh_polygons(&lu, NULL, &m, err, sizeof err) == MM_ERR_INPUT);
    mm_layout l12 = {12, 0, NULL, NULL};
    CHECK(mm_mesh_polygons(&l12, NULL, &m, err, sizeof err) == MM_ERR_INPUT);
    CHECK(strcmp(err, "\"size\" is 12, not a power of two >= 1") == 0);

    /* A good layout as arrays, with a domain; then writing errors. */
    int64_t rect[] = {2, 2, 6, 2, 6, 4, 2, 4};
    size_t r4[] = {0, 4};
    mm_feature pad = {"pad", 0, {1, pstarts, r4, rect}};
    int64_t whole[] = {0, 0, 16, 0, 16, 16, 0, 16, 0, 0};
    size_t r5[] = {0, 5};
    mm_rings domain = {1, pstarts, r5, whole};
    mm_layout ok = {16, 1, &pad, &domain};
    CHECK(mm_mesh_polygons(&ok, NULL, &m, err, sizeof err) == MM_OK && m != NULL);
    CHECK(err[0] == 0);
    CHECK(strcmp(mm_mesh_feature_name(m, 0), "pad") == 0 && mm_mesh_feature_material(m, 0) == 1);
    CHECK(mm_mesh_feature_name(m, 1) == NULL);
    CHECK(mm_mesh_write(m, "out.txt", 0, err, sizeof err) == MM_ERR_USAGE);
    CHECK(mm_mesh_write(m, NULL, 0, err, sizeof err) == MM_ERR_USAGE);
    CHECK(mm_mesh_write(m, "/nonexistent/dir/out.msh", 0, err, sizeof err) == MM_ERR_IO);
    CHECK(mm_mesh_locate_many(m, NULL, 3, NULL) == MM_ERR_USAGE);
    double q[] = {3.0, 3.0, -1.0, 0.0};
    int64_t found[2];
    CHECK(mm_mesh_locate_many(m, q, 2, found) == MM_OK && found[0] >= 0 && found[1] == -1);
    CHECK(mm_mesh_regions(m)[found[0]] == 1);
    CHECK(mm_mesh_validate(m, err, sizeof err) == MM_OK);
    mm_mesh_free(m);

    /* KiCad boards: bad arguments, an unknown layer, not a board; then two layers, one net. */
    CHECK(mm_mesh_kicad_file(NULL, "F.Cu", 0, NULL, NULL, &m, NULL, 0, err, sizeof err) == MM_ERR_USAGE);
    CHECK(strcmp(err, "path is NULL") == 0);
    CHECK(mm_mesh_kicad_file(kicad, NULL, 0, NULL, NULL, &m, NULL, 0, err, sizeof err) == MM_ERR_USAGE);
    CHECK(strcmp(err, "layer is NULL") == 0);
    CHECK(mm_mesh_kicad_file(kicad, "F.Cu\xff", 0, NULL, NULL, &m, NULL, 0, err, sizeof err) == MM_ERR_USAGE);
    const char *bad_nets[] = {"GND", "V\xff", NULL};
    CHECK(mm_mesh_kicad_file(kicad, "F.Cu", 0, bad_nets, NULL, &m, NULL, 0, err, sizeof err) == MM_ERR_USAGE);
    CHECK(mm_mesh_kicad_file(kicad, "F.Cu", 0, NULL, &bad, &m, NULL, 0, err, sizeof err) == MM_ERR_USAGE);
    CHECK(mm_mesh_kicad_file("/nonexistent/b.kicad_pcb", "F.Cu", 0, NULL, NULL, &m, NULL, 0, err, sizeof err) == MM_ERR_IO);
    m = (mm_mesh *)1;
    CHECK(mm_mesh_kicad_file(kicad, "In7.Cu", 0, NULL, NULL, &m, NULL, 0, err, sizeof err) == MM_ERR_INPUT && m == NULL);
    printf("KICAD In7.Cu: %s\n", err);
    char skew_path[4096];
    snprintf(skew_path, sizeof skew_path, "%s/skew.geojson", dir);
    CHECK(mm_mesh_kicad_file(skew_path, "F.Cu", 0, NULL, NULL, &m, NULL, 0, err, sizeof err) == MM_ERR_INPUT);
    CHECK(strstr(err, "KiCad") != NULL);
    const char *layers[] = {"F.Cu", "B.Cu"};
    const char *gnd[] = {"GND", NULL};
    static char summary[4096];
    for (int l = 0; l < 2; l++) {
        for (int n = 0; n < 2; n++) {
            summary[0] = 'x';
            CHECK(mm_mesh_kicad_file(kicad, layers[l], 50000, n ? gnd : NULL, NULL, &m, summary, sizeof summary,
                                     err, sizeof err) == MM_OK);
            CHECK(strncmp(summary, "KiCad board", 11) == 0 && strstr(summary, layers[l]) != NULL);
            CHECK((strstr(summary, "left out by --net") != NULL) == (n == 1));
            CHECK(mm_mesh_validate(m, err, sizeof err) == MM_OK);
            printf("KICAD %s %s: %zu %zu %zu\n", layers[l], n ? "GND" : "all", mm_mesh_vertex_count(m),
                   mm_mesh_triangle_count(m), mm_mesh_boundary_edge_count(m));
            mm_mesh_free(m);
        }
    }

    printf("ok %d checks\n", checks);
    return 0;
}
