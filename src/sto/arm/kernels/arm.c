/* Eqs (1)-(4) of the two-link arm and its RK4 arcs in C: the same operations in the same
 * order as their numba twins in sto/arm/kernels/arm_numba.py (each function names its
 * twin), so that every number is the same bit for bit (compiled with -ffp-contract=off,
 * no fast-math: sto.core.kernels.CFLAGS; sin and cos are the C library's in both).
 * Arrays are C-contiguous; the caller allocates the results. node_tol is
 * sto.core.constants.NODE_TOL. */
#include <math.h>
#include <stdint.h>

#define DEN0 (7.0 / 36.0) /* DEN0 of arm_numba.py */

/* affine_sc_kernel: Eqs (1)-(2) in control-affine form (erratum 1: mu = M/m), at
 * s = sin(theta_e), c = cos(theta_e) */
static inline void affine_sc(double ws, double we, double s, double c, double mu, double* d1,
                             double* d2, double* g11, double* g12, double* g21, double* g22,
                             double* den) {
  double k = mu + 0.5;
  double a = mu + 1.0 / 3.0;
  double b = mu + 4.0 / 3.0;
  *den = DEN0 + 2.0 / 3.0 * mu + k * k * s * s;
  *d1 = k * k * s * c * ws * ws + k * a * s * we * we;
  *d2 = -k * b * s * ws * ws - k * k * s * c * we * we;
  *g11 = a;
  *g12 = -(a + k * c);
  *g21 = -k * c;
  *g22 = b + k * c;
}

/* affine_kernel */
static inline void affine(double ws, double we, double the, double mu, double* d1,
                          double* d2, double* g11, double* g12, double* g21, double* g22,
                          double* den) {
  affine_sc(ws, we, sin(the), cos(the), mu, d1, d2, g11, g12, g21, g22, den);
}

/* accel_sc_kernel: omega_s', omega_e' of Eqs (1)-(2), their numerators and denominator */
static inline void accel_sc(double ws, double we, double s, double c, double us, double ue,
                            double mu, double* w1, double* w2, double* n1o, double* n2o,
                            double* deno) {
  double d1, d2, g11, g12, g21, g22, den, n1, n2;
  affine_sc(ws, we, s, c, mu, &d1, &d2, &g11, &g12, &g21, &g22, &den);
  n1 = d1 + g11 * us + g12 * ue;
  n2 = d2 + g21 * us + g22 * ue;
  *w1 = n1 / den;
  *w2 = n2 / den;
  *n1o = n1;
  *n2o = n2;
  *deno = den;
}

/* jac_entries_sc_kernel: the six state-dependent entries of f_x, at s, c and the
 * numerators n1, n2 and denominator den of accel_sc at the same point */
static inline void jac_entries_sc(double ws, double we, double s, double c, double us,
                                  double ue, double mu, double n1, double n2, double den,
                                  double* j) {
  double k = mu + 0.5;
  double a = mu + 1.0 / 3.0;
  double b = mu + 4.0 / 3.0;
  double c2 = c * c - s * s;
  double dden, dn1, dn2;
  dden = 2.0 * k * k * s * c;
  dn1 = k * k * c2 * ws * ws + k * a * c * we * we + k * s * ue;
  dn2 = -k * b * c * ws * ws - k * k * c2 * we * we + k * s * us - k * s * ue;
  j[0] = 2.0 * k * k * s * c * ws / den;
  j[1] = 2.0 * k * a * s * we / den;
  j[2] = (dn1 * den - n1 * dden) / (den * den);
  j[3] = -2.0 * k * b * s * ws / den;
  j[4] = -2.0 * k * k * s * c * we / den;
  j[5] = (dn2 * den - n2 * dden) / (den * den);
}

/* jac_entries_kernel */
static inline void jac_entries(double ws, double we, double the, double us, double ue,
                               double mu, double* j) {
  double s = sin(the), c = cos(the), w1, w2, n1, n2, den;
  accel_sc(ws, we, s, c, us, ue, mu, &w1, &w2, &n1, &n2, &den);
  jac_entries_sc(ws, we, s, c, us, ue, mu, n1, n2, den, j);
}

/* rhs_kernel: Eqs (1)-(4) for one state */
static inline void rhs1(const double* x, double us, double ue, double mu, double* out) {
  double n1, n2, den;
  accel_sc(x[0], x[1], sin(x[2]), cos(x[2]), us, ue, mu, &out[0], &out[1], &n1, &n2, &den);
  out[2] = x[1] - x[0];
  out[3] = x[0];
}

/* fu_kernel: f_u (4, 2) */
static inline void fu1(const double* x, double mu, double* out) {
  double d1, d2, g11, g12, g21, g22, den;
  int i;
  affine(x[0], x[1], x[2], mu, &d1, &d2, &g11, &g12, &g21, &g22, &den);
  for (i = 0; i < 8; ++i) out[i] = 0.0;
  out[0] = g11 / den;
  out[1] = g12 / den;
  out[2] = g21 / den;
  out[3] = g22 / den;
}

void sto_arm_rhs(const double* x, double us, double ue, double mu, double* out) {
  rhs1(x, us, ue, mu, out);
}

void sto_arm_jac(const double* x, double us, double ue, double mu, double* J) {
  double j[6];
  int i;
  for (i = 0; i < 16; ++i) J[i] = 0.0;
  jac_entries(x[0], x[1], x[2], us, ue, mu, j);
  J[0] = j[0];
  J[1] = j[1];
  J[2] = j[2];
  J[4] = j[3];
  J[5] = j[4];
  J[6] = j[5];
  J[8] = -1.0;
  J[9] = 1.0;
  J[12] = 1.0;
}

void sto_arm_fu(const double* x, double mu, double* out) { fu1(x, mu, out); }

/* _rhs_many */
void sto_arm_rhs_many(int64_t M, const double* X, const double* U, double mu, double* out) {
  int64_t i;
  for (i = 0; i < M; ++i) rhs1(X + 4 * i, U[2 * i], U[2 * i + 1], mu, out + 4 * i);
}

/* _fu_many */
void sto_arm_fu_many(int64_t M, const double* X, double mu, double* out) {
  int64_t i;
  for (i = 0; i < M; ++i) fu1(X + 4 * i, mu, out + 8 * i);
}

/* _aug_rhs: Eqs (1)-(4) for y[:4] and, if stm, P' = f_x P for the row-major y[4:20]
 * (sin, cos and the accelerations once for both) */
static inline void aug_rhs(const double* y, double us, double ue, double mu, double* out,
                           int stm) {
  double ws = y[0], we = y[1], the = y[2], n1, n2, den;
  double s = sin(the), c = cos(the);
  int col;
  accel_sc(ws, we, s, c, us, ue, mu, &out[0], &out[1], &n1, &n2, &den);
  out[2] = we - ws;
  out[3] = ws;
  if (stm) {
    double j[6];
    jac_entries_sc(ws, we, s, c, us, ue, mu, n1, n2, den, j);
    for (col = 0; col < 4; ++col) {
      double p0 = y[4 + col], p1 = y[8 + col], p2 = y[12 + col];
      out[4 + col] = j[0] * p0 + j[1] * p1 + j[2] * p2;
      out[8 + col] = j[3] * p0 + j[4] * p1 + j[5] * p2;
      out[12 + col] = p1 - p0;
      out[16 + col] = p0;
    }
  }
}

/* _rk4: one classical RK4 step of length h on y, in place */
static void rk4(double* y, double h, double us, double ue, double mu, int stm, double* k1,
                double* k2, double* k3, double* k4, double* tmp) {
  int n = stm ? 20 : 4, i;
  aug_rhs(y, us, ue, mu, k1, stm);
  for (i = 0; i < n; ++i) tmp[i] = y[i] + 0.5 * h * k1[i];
  aug_rhs(tmp, us, ue, mu, k2, stm);
  for (i = 0; i < n; ++i) tmp[i] = y[i] + 0.5 * h * k2[i];
  aug_rhs(tmp, us, ue, mu, k3, stm);
  for (i = 0; i < n; ++i) tmp[i] = y[i] + h * k3[i];
  aug_rhs(tmp, us, ue, mu, k4, stm);
  for (i = 0; i < n; ++i) y[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
}

/* _next_node: end of the substep that starts at t inside an arc ending at b */
static inline double next_node(double t, double b, double hgrid, double node_tol) {
  double g = (floor(t / hgrid) + 1.0) * hgrid;
  if (g - t < node_tol * hgrid) g += hgrid;
  if (b - g < node_tol * hgrid) return b;
  return (b < g) ? b : g; /* min(g, b) */
}

/* _flow_arcs: X (K + 1, 4) and, with stm, PHI (K, 4, 4) */
void sto_arm_flow_arcs(int64_t K, const double* x0, const double* times, const double* U,
                       double hgrid, double mu, int stm, double node_tol, double* X,
                       double* PHI) {
  double y[20] = {0.0}, k1[20], k2[20], k3[20], k4[20], tmp[20];
  int64_t kk;
  int i, j;
  for (i = 0; i < 4; ++i) {
    y[i] = x0[i];
    X[i] = x0[i];
  }
  for (kk = 0; kk < K; ++kk) {
    double a = times[kk], b = times[kk + 1], t;
    if (stm) {
      for (i = 0; i < 16; ++i) y[4 + i] = 0.0;
      y[4] = y[9] = y[14] = y[19] = 1.0;
    }
    t = a;
    while (t < b) {
      double nxt = next_node(t, b, hgrid, node_tol);
      rk4(y, nxt - t, U[2 * kk], U[2 * kk + 1], mu, stm, k1, k2, k3, k4, tmp);
      t = nxt;
    }
    for (i = 0; i < 4; ++i) X[(kk + 1) * 4 + i] = y[i];
    if (stm)
      for (i = 0; i < 4; ++i)
        for (j = 0; j < 4; ++j) PHI[kk * 16 + i * 4 + j] = y[4 + 4 * i + j];
  }
}

/* _flow_jumps: sto_arm_flow_arcs with the transition matrices, then f on both sides of
 * each interior arc boundary and at tf by rhs1 (as sto_arm_rhs_many and sto_arm_rhs):
 * F (K, 4), row k - 1 = f(X_k, U_{k-1}) - f(X_k, U_k) for k = 1 .. K - 1 (the jump of
 * Eq. 26), row K - 1 = f(X_K, U_{K-1}) */
void sto_arm_flow_jumps(int64_t K, const double* x0, const double* times, const double* U,
                        double hgrid, double mu, double node_tol, double* X, double* PHI,
                        double* F) {
  double fm[4], fp[4];
  int64_t k;
  int i;
  if (K < 1) return;
  sto_arm_flow_arcs(K, x0, times, U, hgrid, mu, 1, node_tol, X, PHI);
  for (k = 1; k < K; ++k) {
    rhs1(X + 4 * k, U[2 * (k - 1)], U[2 * (k - 1) + 1], mu, fm);
    rhs1(X + 4 * k, U[2 * k], U[2 * k + 1], mu, fp);
    for (i = 0; i < 4; ++i) F[4 * (k - 1) + i] = fm[i] - fp[i];
  }
  rhs1(X + 4 * K, U[2 * (K - 1)], U[2 * (K - 1) + 1], mu, F + 4 * (K - 1));
}

/* _count_nodes */
int64_t sto_arm_count_nodes(int64_t K, const double* times, double hgrid, double node_tol) {
  int64_t total = 1, kk;
  for (kk = 0; kk < K; ++kk) {
    double t = times[kk], b = times[kk + 1];
    while (t < b) {
      t = next_node(t, b, hgrid, node_tol);
      total += 1;
    }
  }
  return total;
}

/* _nodes_into: T (M,), X (M, 4), A (M,) zeroed by the caller; XB (K + 1, 4) the states
 * at the arc boundaries, those of _flow_arcs without stm (NULL: not asked for) */
void sto_arm_nodes_arcs(int64_t K, const double* x0, const double* times, const double* U,
                        double hgrid, double mu, double node_tol, double* T, double* X,
                        int64_t* A, double* XB) {
  double y[20] = {0.0}, k1[20], k2[20], k3[20], k4[20], tmp[20];
  int64_t i = 1, kk;
  int q;
  for (q = 0; q < 4; ++q) {
    y[q] = x0[q];
    X[q] = x0[q];
    if (XB) XB[q] = x0[q];
  }
  T[0] = 0.0;
  for (kk = 0; kk < K; ++kk) {
    double t = times[kk], b = times[kk + 1];
    while (t < b) {
      double nxt = next_node(t, b, hgrid, node_tol);
      rk4(y, nxt - t, U[2 * kk], U[2 * kk + 1], mu, 0, k1, k2, k3, k4, tmp);
      t = nxt;
      T[i] = t;
      for (q = 0; q < 4; ++q) X[i * 4 + q] = y[q];
      A[i] = kk;
      i += 1;
    }
    if (XB)
      for (q = 0; q < 4; ++q) XB[(kk + 1) * 4 + q] = y[q];
  }
}

/* _costate_rhs: x' = f(x, u), Lambda' = -f_x^T Lambda (Eq. 10); f: scratch */
static inline void costate_rhs(const double* y, double us, double ue, double mu, double* out,
                               double* f) {
  double j[6], l0, l1, l2, l3, n1, n2, den;
  double s = sin(y[2]), c = cos(y[2]);
  int i;
  accel_sc(y[0], y[1], s, c, us, ue, mu, &f[0], &f[1], &n1, &n2, &den);
  f[2] = y[1] - y[0];
  f[3] = y[0];
  jac_entries_sc(y[0], y[1], s, c, us, ue, mu, n1, n2, den, j);
  l0 = y[4];
  l1 = y[5];
  l2 = y[6];
  l3 = y[7];
  for (i = 0; i < 4; ++i) out[i] = f[i];
  out[4] = -(j[0] * l0 + j[3] * l1 - l2 + l3);
  out[5] = -(j[1] * l0 + j[4] * l1 + l2);
  out[6] = -(j[2] * l0 + j[5] * l1);
  out[7] = 0.0;
}

/* _costate_arcs: T (M,), X (M, 4), L (M, 4); nodes: scratch of M */
void sto_arm_costate_arcs(int64_t K, int64_t M, const double* xf, const double* lamf,
                          const double* times, const double* U, double hgrid, double mu,
                          double node_tol, double* T, double* X, double* L, double* nodes) {
  double y[8], k1[8], k2[8], k3[8], k4[8], tmp[8], f[20];
  int64_t i = M - 1, kk, nn, jj;
  int q;
  for (q = 0; q < 4; ++q) {
    y[q] = xf[q];
    y[4 + q] = lamf[q];
  }
  T[i] = times[K];
  for (q = 0; q < 4; ++q) {
    X[i * 4 + q] = y[q];
    L[i * 4 + q] = y[4 + q];
  }
  for (kk = K - 1; kk >= 0; --kk) {
    double a = times[kk], b = times[kk + 1], t, us, ue;
    nn = 0;
    t = a;
    nodes[0] = a;
    while (t < b) {
      t = next_node(t, b, hgrid, node_tol);
      nn += 1;
      nodes[nn] = t;
    }
    us = U[2 * kk];
    ue = U[2 * kk + 1];
    for (jj = nn; jj > 0; --jj) {
      double h = nodes[jj - 1] - nodes[jj];
      costate_rhs(y, us, ue, mu, k1, f);
      for (q = 0; q < 8; ++q) tmp[q] = y[q] + 0.5 * h * k1[q];
      costate_rhs(tmp, us, ue, mu, k2, f);
      for (q = 0; q < 8; ++q) tmp[q] = y[q] + 0.5 * h * k2[q];
      costate_rhs(tmp, us, ue, mu, k3, f);
      for (q = 0; q < 8; ++q) tmp[q] = y[q] + h * k3[q];
      costate_rhs(tmp, us, ue, mu, k4, f);
      for (q = 0; q < 8; ++q)
        y[q] += h / 6.0 * (k1[q] + 2.0 * k2[q] + 2.0 * k3[q] + k4[q]);
      i -= 1;
      T[i] = nodes[jj - 1];
      for (q = 0; q < 4; ++q) {
        X[i * 4 + q] = y[q];
        L[i * 4 + q] = y[4 + q];
      }
    }
  }
}
