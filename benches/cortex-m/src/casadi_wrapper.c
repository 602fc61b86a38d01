/* CasADi's generated function behind the harness's C ABI: inputs as four arrays, the 18 outputs
 * written through result pointers into one flat array in export order (sizes as step_exact_sparsity_out). */
#ifndef casadi_real
#define casadi_real double
#endif

int step_exact(const casadi_real **arg, casadi_real **res, long long int *iw, casadi_real *w, int mem);

static const int OUT_SIZES[18] = {3, 1, 1, 1, 4, 3, 1, 3, 3, 3, 3, 3, 4, 3, 3, 3, 1, 1};

static casadi_real *res[18];

/* The result pointers into one flat array, once (a caller with fixed output buffers sets them up
 * at init, not per step). */
void qt_casadi_init(casadi_real *out) {
  int off = 0;
  for (int i = 0; i < 18; i++) {
    res[i] = out + off;
    off += OUT_SIZES[i];
  }
}

void qt_casadi_step(const casadi_real *x, const casadi_real *r, const casadi_real *p,
                    const casadi_real *fd) {
  const casadi_real *arg[4] = {x, r, p, fd};
  step_exact(arg, res, 0, 0, 0);
}
