/* Times (or evaluates) one CasADi-generated function over a set of points.
 *
 *   harness points.bin check out.bin     every point once, the output nonzeros to out.bin
 *   harness points.bin time CALLS ROUNDS  ns per call: the median and the minimum over ROUNDS
 *   harness points.bin count CALLS        CALLS calls, nothing printed (for callgrind)
 *
 * points.bin: NPTS records of NP + NX + NU doubles (p, x, u). FN is the generated function
 * (compiled from its own translation unit, so nothing is inlined into the loop); its inputs
 * are (p, x, u), its outputs dense vectors of nonzeros. Each call takes the next point in
 * turn, as the criterion bench `benches/dynamics.rs` does. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include FN_HEADER

#define CAT2(a, b) a##b
#define CAT(a, b) CAT2(a, b)
#define F FN
#define F_WORK CAT(FN, _work)
#define F_N_OUT CAT(FN, _n_out)
#define F_SP_OUT CAT(FN, _sparsity_out)

enum { NP = NPAR, NX = NSTATE, NU = NIN, NPTS = NPOINTS };

static double pts[NPTS][NP + NX + NU];

static double now(void) {
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return t.tv_sec * 1e9 + t.tv_nsec;
}

static int cmp(const void *a, const void *b) {
  double x = *(const double *)a, y = *(const double *)b;
  return (x > y) - (x < y);
}

int main(int argc, char **argv) {
  if (argc < 3) return 2;
  FILE *fp = fopen(argv[1], "rb");
  if (!fp || fread(pts, sizeof pts, 1, fp) != 1) { fprintf(stderr, "cannot read %s\n", argv[1]); return 2; }
  fclose(fp);
  casadi_int sz_arg, sz_res, sz_iw, sz_w;
  F_WORK(&sz_arg, &sz_res, &sz_iw, &sz_w);
  const casadi_real **arg = calloc(sz_arg + 3, sizeof *arg);
  casadi_real **res = calloc(sz_res + 3, sizeof *res);
  casadi_int *iw = calloc(sz_iw + 1, sizeof *iw);
  casadi_real *w = calloc(sz_w + 1, sizeof *w);
  casadi_int nout = F_N_OUT();
  casadi_int nnz[8];
  static casadi_real out[8][1024];
  for (casadi_int i = 0; i < nout; i++) {
    const casadi_int *sp = F_SP_OUT(i);
    /* CasADi's compact form: {nrow, ncol, 1} is a dense pattern, otherwise colind[0] = 0. */
    nnz[i] = sp[2] == 1 ? sp[0] * sp[1] : sp[2 + sp[1]];
    res[i] = out[i];
  }
  if (!strcmp(argv[2], "check")) {
    FILE *fo = fopen(argv[3], "wb");
    for (int k = 0; k < NPTS; k++) {
      arg[0] = pts[k]; arg[1] = pts[k] + NP; arg[2] = pts[k] + NP + NX;
      if (F(arg, res, iw, w, 0)) return 1;
      for (casadi_int i = 0; i < nout; i++) fwrite(out[i], sizeof(double), nnz[i], fo);
    }
    fclose(fo);
    return 0;
  }
  long calls = atol(argv[3]);
  int rounds = argc > 4 ? atoi(argv[4]) : 1;
  double *ns = calloc(rounds, sizeof *ns);
  for (int r = 0; r < rounds; r++) {
    double t0 = now();
    for (long c = 0; c < calls; c++) {
      const double *pt = pts[c % NPTS];
      arg[0] = pt; arg[1] = pt + NP; arg[2] = pt + NP + NX;
      F(arg, res, iw, w, 0);
      __asm__ volatile("" ::: "memory"); /* the outputs are used, as black_box does */
    }
    ns[r] = (now() - t0) / (calls ? calls : 1);
  }
  if (!strcmp(argv[2], "time")) {
    qsort(ns, rounds, sizeof *ns, cmp);
    printf("%.3f %.3f\n", ns[rounds / 2], ns[0]);
  }
  return 0;
}
