/* SLICOT's SB02MD (Schur method on the Hamiltonian) on the cold solves of crane's
 * `control/riccati/cold` bench, called directly through its Fortran entry point in slycot's
 * shared library (no Python in the loop).
 *
 *   harness PYLIB LIB instants.bin check CALLS out.bin   CALLS solves, each X to out.bin
 *   harness PYLIB LIB instants.bin time CALLS ROUNDS     ns per solve: the median and the
 *                                                        smallest round of ROUNDS rounds
 *
 * LIB is slycot's `_wrapper.so` (it exports `sb02md_`); PYLIB the Python library whose
 * symbols that extension module refers to (loaded first, never called: no interpreter runs). instants.bin is written by
 * `control_loop export`: the count n, Q, then A and S of every instant (8 x 8, column-major
 * doubles). Solve k takes instant (37 k) mod n, as the bench does. SB02MD solves
 * A'X + XA - XGX + Q = 0 with G = S (here indefinite) for the stabilizing X, the equation
 * crane's `solve_care` solves. Every solve gets fresh copies of A, G and Q (SB02MD overwrites
 * Q with X) and the same preallocated workspace. */
#include <dlfcn.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

enum { N = 8, N2 = 2 * N, LDWORK = 64 * N };

typedef void sb02md_fn(const char *dico, const char *hinv, const char *uplo, const char *scal,
                       const char *sort, const int *n, double *a, const int *lda, double *g,
                       const int *ldg, double *q, const int *ldq, double *rcond, double *wr,
                       double *wi, double *s, const int *lds, double *u, const int *ldu,
                       int *iwork, double *dwork, const int *ldwork, int *bwork, int *info,
                       size_t, size_t, size_t, size_t, size_t);

static double now(void) {
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return t.tv_sec * 1e9 + t.tv_nsec;
}

static int cmp(const void *a, const void *b) {
  double x = *(const double *)a, y = *(const double *)b;
  return (x > y) - (x < y);
}

static sb02md_fn *sb02md;
static double wr[N2], wi[N2], s[N2 * N2], u[N2 * N2], dwork[LDWORK];
static int iwork[N2], bwork[N2];

/* One solve of instant (a, g) with weight q; the solution is left in x. Returns INFO. */
static int solve(const double *a0, const double *g0, const double *q0, double *x) {
  double a[N * N], g[N * N];
  memcpy(a, a0, sizeof a);
  memcpy(g, g0, sizeof g);
  memcpy(x, q0, sizeof a);
  const int n = N, ld = N, lds = N2, ldw = LDWORK;
  double rcond;
  int info = 0;
  /* Continuous time, upper triangles, no scaling, stable eigenvalues first: slycot's
   * defaults (and python-control's call). */
  sb02md("C", "D", "U", "N", "S", &n, a, &ld, g, &ld, x, &ld, &rcond, wr, wi, s, &lds, u, &lds,
         iwork, dwork, &ldw, bwork, &info, 1, 1, 1, 1, 1);
  return info;
}

int main(int argc, char **argv) {
  if (argc < 7) {
    fprintf(stderr,
            "usage: harness PYLIB LIB instants.bin check CALLS out.bin | time CALLS ROUNDS\n");
    return 2;
  }
  if (!dlopen(argv[1], RTLD_NOW | RTLD_GLOBAL)) {
    fprintf(stderr, "cannot load %s: %s\n", argv[1], dlerror());
    return 2;
  }
  argv++;
  void *lib = dlopen(argv[1], RTLD_NOW);
  if (!lib || !(sb02md = (sb02md_fn *)dlsym(lib, "sb02md_"))) {
    fprintf(stderr, "cannot load sb02md_ from %s: %s\n", argv[1], dlerror());
    return 2;
  }
  FILE *fp = fopen(argv[2], "rb");
  double count;
  if (!fp || fread(&count, sizeof count, 1, fp) != 1) {
    fprintf(stderr, "cannot read %s\n", argv[2]);
    return 2;
  }
  size_t n = (size_t)count, len = N * N * (1 + 2 * n);
  double *data = malloc(len * sizeof *data);
  if (fread(data, sizeof *data, len, fp) != len) {
    fprintf(stderr, "%s is shorter than its count says\n", argv[2]);
    return 2;
  }
  fclose(fp);
  const double *q = data;
#define A(i) (data + N * N * (1 + 2 * (i)))
#define G(i) (data + N * N * (2 + 2 * (i)))
  long calls = atol(argv[4]);
  double x[N * N];
  if (!strcmp(argv[3], "check")) {
    FILE *fo = fopen(argv[5], "wb");
    for (long k = 0; k < calls; k++) {
      size_t i = (37 * (size_t)k) % n;
      int info = solve(A(i), G(i), q, x);
      if (info != 0) {
        fprintf(stderr, "SB02MD: INFO = %d at instant %zu\n", info, i);
        return 1;
      }
      fwrite(x, sizeof x, 1, fo);
    }
    fclose(fo);
    return 0;
  }
  if (!strcmp(argv[3], "time")) {
    int rounds = atoi(argv[5]);
    double *per = malloc(rounds * sizeof *per);
    size_t k = 0;
    for (int r = 0; r < rounds; r++) {
      double t0 = now();
      for (long c = 0; c < calls; c++, k++) {
        size_t i = (37 * k) % n;
        if (solve(A(i), G(i), q, x) != 0) return 1;
      }
      per[r] = (now() - t0) / calls;
    }
    qsort(per, rounds, sizeof *per, cmp);
    printf("median %.1f min %.1f\n", per[rounds / 2], per[0]);
    return 0;
  }
  fprintf(stderr, "unknown mode %s\n", argv[3]);
  return 2;
}
