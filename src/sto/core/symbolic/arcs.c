/* The arcs of a SymbolicSystem in C: the step nodes of sto.core.system.substeps and the
 * RK4 steps of one CasADi-generated step function chained over them, in one call.
 *
 * Appended to CasADi's code of the step function by sto.core.symbolic.kernels, after
 * macros naming it and its sizes:
 *   STO_STEP      the generated function (arg: y, u, h; res: y')
 *   STO_KIND      1: sto_step (y = x), 2: sto_step_stm (y = (x, P row by row), u with a
 *                 last entry 1.0 on an arc's first step), 3: sto_step_costate
 *                 (y = (x, Lambda))
 *   STO_N, STO_M  states and controls; STO_SZ_ARG, STO_SZ_RES, STO_SZ_IW, STO_SZ_W the
 *                 generated function's work sizes
 * The nodes are those of the numba twin sto.core.symbolic.nodes_numba.step_nodes (the
 * same operations in the same order: every node, step length and state is the same bit
 * for bit; compiled with -ffp-contract=off, no fast-math). Arrays are C-contiguous; the
 * caller allocates the results. Each function returns -1 where the step function fails. */
#include <stdint.h>

#if STO_KIND == 2
#define STO_Y (STO_N + STO_N * STO_N)
#define STO_U (STO_M + 1)
#elif STO_KIND == 3
#define STO_Y (2 * STO_N)
#define STO_U STO_M
#else
#define STO_Y STO_N
#define STO_U STO_M
#endif

/* next_node (nodes_numba): the node after t of an arc ending at b */
static double sto_next_node(double t, double b, double hgrid, double tol) {
  double g = (floor(t / hgrid) + 1.0) * hgrid;
  if (g - t < tol * hgrid) g += hgrid;
  if (b - g < tol * hgrid) return b; /* a node at the arc's end to rounding: the end */
  return b < g ? b : g;              /* Python's min(g, b) */
}

/* the number of steps of all arcs */
static int64_t sto_count(int64_t K, const double* times, double hgrid, double tol) {
  int64_t k, M = 0;
  for (k = 0; k < K; ++k) {
    double t = times[k], b = times[k + 1];
    while (t < b) {
      t = sto_next_node(t, b, hgrid, tol);
      M += 1;
    }
  }
  return M;
}

/* one step y -> yn of control u and length h */
static int sto_step1(const double* y, const double* u, double h, double* yn) {
  const casadi_real* arg[STO_SZ_ARG];
  casadi_real* res[STO_SZ_RES];
  casadi_int iw[STO_SZ_IW];
  casadi_real w[STO_SZ_W];
  arg[0] = y;
  arg[1] = u;
  arg[2] = &h;
  res[0] = yn;
  return STO_STEP(arg, res, iw, w, 0);
}

#if STO_KIND == 1
/* states_arcs: the states X (K + 1, n) at the arc boundaries */
CASADI_SYMBOL_EXPORT int sto_sym_states(int64_t K, const double* x0, const double* times,
                                        const double* U, double hgrid, double tol, double* X) {
  double ya[STO_Y], yb[STO_Y], *y = ya, *yn = yb, *s;
  int64_t k, i;
  for (i = 0; i < STO_N; ++i) X[i] = y[i] = x0[i];
  for (k = 0; k < K; ++k) {
    double t = times[k], b = times[k + 1];
    while (t < b) {
      double tn = sto_next_node(t, b, hgrid, tol);
      if (sto_step1(y, U + k * STO_M, tn - t, yn)) return -1;
      s = y, y = yn, yn = s;
      t = tn;
    }
    for (i = 0; i < STO_N; ++i) X[(k + 1) * STO_N + i] = y[i];
  }
  return 0;
}

/* nodes_arcs: M steps; where M <= cap, the node times T (M + 1) with T[0] = 0, the
 * states X (M + 1, n) there and the arc A (M + 1) of each (A[0] = 0). Returns M. */
CASADI_SYMBOL_EXPORT int64_t sto_sym_nodes(int64_t K, const double* x0, const double* times,
                                           const double* U, double hgrid, double tol,
                                           int64_t cap, double* T, double* X, int64_t* A) {
  int64_t k, i, j = 0, M = sto_count(K, times, hgrid, tol);
  if (M > cap) return M;
  T[0] = 0.0;
  A[0] = 0;
  for (i = 0; i < STO_N; ++i) X[i] = x0[i];
  for (k = 0; k < K; ++k) {
    double t = times[k], b = times[k + 1];
    while (t < b) {
      double tn = sto_next_node(t, b, hgrid, tol);
      if (sto_step1(X + j * STO_N, U + k * STO_M, tn - t, X + (j + 1) * STO_N)) return -1;
      T[j + 1] = tn;
      A[j + 1] = k;
      j += 1;
      t = tn;
    }
  }
  return M;
}
#endif

#if STO_KIND == 2
/* flow_arcs: the states X (K + 1, n) at the arc boundaries and each arc's transition
 * matrix PHI (K, n, n) (the identity for an arc without steps) */
CASADI_SYMBOL_EXPORT int sto_sym_flow(int64_t K, const double* x0, const double* times,
                                      const double* U, double hgrid, double tol, double* X,
                                      double* PHI) {
  double ya[STO_Y], yb[STO_Y], ur[STO_U], *y = ya, *yn = yb, *s;
  int64_t k, i, c;
  for (i = 0; i < STO_N; ++i) X[i] = y[i] = x0[i];
  for (i = 0; i < STO_N * STO_N; ++i) y[STO_N + i] = (i % (STO_N + 1) == 0) ? 1.0 : 0.0;
  for (k = 0; k < K; ++k) {
    double t = times[k], b = times[k + 1];
    int first = 1;
    for (c = 0; c < STO_M; ++c) ur[c] = U[k * STO_M + c];
    while (t < b) {
      double tn = sto_next_node(t, b, hgrid, tol);
      ur[STO_M] = first ? 1.0 : 0.0; /* the arc's first step restarts P at I */
      if (sto_step1(y, ur, tn - t, yn)) return -1;
      s = y, y = yn, yn = s;
      first = 0;
      t = tn;
    }
    for (i = 0; i < STO_N; ++i) X[(k + 1) * STO_N + i] = y[i];
    for (i = 0; i < STO_N * STO_N; ++i)
      PHI[k * STO_N * STO_N + i] = first ? ((i % (STO_N + 1) == 0) ? 1.0 : 0.0) : y[STO_N + i];
  }
  return 0;
}
#endif

#if STO_KIND == 3
/* costate_arcs: M steps; where M <= cap, the forward nodes T (M + 1) (T[M] = times[K]),
 * and backward from (xf, lamf) at tf on them (step lengths -h, Eq. 10) the states X
 * (M + 1, n) and costates L (M + 1, n); S (M) is scratch. Returns M. */
CASADI_SYMBOL_EXPORT int64_t sto_sym_costate(int64_t K, const double* xf, const double* lamf,
                                             const double* times, const double* U,
                                             double hgrid, double tol, int64_t cap, double* T,
                                             double* X, double* L, int64_t* S) {
  double ya[STO_Y], yb[STO_Y], *y = ya, *yn = yb, *s;
  int64_t k, i, j = 0, M = sto_count(K, times, hgrid, tol);
  if (M > cap) return M;
  T[0] = times[0];
  for (k = 0; k < K; ++k) {
    double t = times[k], b = times[k + 1];
    while (t < b) {
      t = sto_next_node(t, b, hgrid, tol);
      T[j + 1] = t;
      S[j] = k;
      j += 1;
    }
  }
  for (i = 0; i < STO_N; ++i) {
    X[M * STO_N + i] = y[i] = xf[i];
    L[M * STO_N + i] = y[STO_N + i] = lamf[i];
  }
  for (j = M - 1; j >= 0; --j) {
    if (sto_step1(y, U + S[j] * STO_M, -(T[j + 1] - T[j]), yn)) return -1;
    s = y, y = yn, yn = s;
    for (i = 0; i < STO_N; ++i) {
      X[j * STO_N + i] = y[i];
      L[j * STO_N + i] = y[STO_N + i];
    }
  }
  T[M] = times[K];
  return M;
}
#endif
