/* p4est's side of the whole-pipeline comparison (docs/BENCHMARKS.md, issue 10).
 *
 * Builds a p4est forest from the same unbalanced leaves as mortonmesh (the file
 * `mortonmesh tree --balance none` writes: one `x y level` line per leaf, in Morton order,
 * x and y in grid units of a 2^D grid), then face-balances it and numbers its nodes
 * (ghost layer + lnodes), one MPI rank. Reading the file is not timed; the build is
 * p4est_build_add of each leaf in order (the cheapest way into p4est: no geometry).
 *
 * Not part of the crate's build or tests; `benches/p4est/run.sh` builds and runs it.
 * Needs Debian's libp4est-dev and libopenmpi-dev. */
#include <p4est_build.h>
#include <p4est_extended.h>
#include <p4est_ghost.h>
#include <p4est_lnodes.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

static double now(void)
{
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return t.tv_sec + 1e-9 * t.tv_nsec;
}

int main(int argc, char **argv)
{
  if (argc < 3) {
    fprintf(stderr, "usage: %s LEAVES.txt D [REPEAT [DEGREE]]\n", argv[0]);
    return 2;
  }
  int D = atoi(argv[2]);
  int repeat = argc > 3 ? atoi(argv[3]) : 3;
  int degree = argc > 4 ? atoi(argv[4]) : 1;
  int shift = P4EST_MAXLEVEL - D;
  if (D < 0 || D > P4EST_QMAXLEVEL) {
    fprintf(stderr, "D must be 0..%d\n", P4EST_QMAXLEVEL);
    return 2;
  }

  FILE *f = fopen(argv[1], "r");
  if (!f) {
    perror(argv[1]);
    return 2;
  }
  size_t n = 0, cap = 1 << 20;
  p4est_quadrant_t *qs = malloc(cap * sizeof *qs);
  long x, y;
  int level;
  while (fscanf(f, "%ld %ld %d", &x, &y, &level) == 3) {
    if (n == cap)
      qs = realloc(qs, (cap *= 2) * sizeof *qs);
    p4est_quadrant_t *q = &qs[n++];
    P4EST_QUADRANT_INIT(q);
    q->x = (p4est_qcoord_t) (x << shift);
    q->y = (p4est_qcoord_t) (y << shift);
    q->level = (int8_t) level;
  }
  fclose(f);

  sc_MPI_Init(&argc, &argv);
  sc_init(sc_MPI_COMM_WORLD, 0, 0, NULL, SC_LP_ERROR);
  p4est_init(NULL, SC_LP_ERROR);
  p4est_connectivity_t *conn = p4est_connectivity_new_unitsquare();

  printf("leaves %zu, D %d, lnodes degree %d\n", n, D, degree);
  printf("run build_s balance_s ghost_s lnodes_s total_s balanced_leaves nodes\n");
  for (int r = 0; r < repeat; ++r) {
    double t0 = now();
    p4est_t *root = p4est_new(sc_MPI_COMM_WORLD, conn, 0, NULL, NULL);
    p4est_build_t *build = p4est_build_new(root, 0, NULL, NULL);
    for (size_t i = 0; i < n; ++i)
      p4est_build_add(build, 0, &qs[i]);
    p4est_t *p4est = p4est_build_complete(build);
    p4est_destroy(root);
    double t1 = now();
    p4est_balance(p4est, P4EST_CONNECT_FACE, NULL);
    double t2 = now();
    p4est_ghost_t *ghost = p4est_ghost_new(p4est, P4EST_CONNECT_FULL);
    double t3 = now();
    p4est_lnodes_t *lnodes = p4est_lnodes_new(p4est, ghost, degree);
    double t4 = now();
    printf("%d %.3f %.3f %.3f %.3f %.3f %lld %d\n", r, t1 - t0, t2 - t1, t3 - t2, t4 - t3,
           t4 - t0, (long long) p4est->global_num_quadrants, lnodes->num_local_nodes);
    fflush(stdout);
    p4est_lnodes_destroy(lnodes);
    p4est_ghost_destroy(ghost);
    p4est_destroy(p4est);
  }
  p4est_connectivity_destroy(conn);
  free(qs);
  sc_finalize();
  sc_MPI_Finalize();
  return 0;
}
