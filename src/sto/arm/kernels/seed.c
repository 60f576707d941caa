/* The Seed's RK4 step map on the two-link arm with its Jacobians, in C: the same
 * operations in the same order as the numba twins in sto/arm/kernels/seed_numba.py (each
 * function names its twin), so that every number is the same bit for bit. Compiled
 * appended to arm.c (sto.arm.kernels.seed_c), whose affine, accel_sc and jac_entries
 * (Eqs 1-2 and their f_x) it calls, as the twins call arm_numba's. Arrays are
 * C-contiguous; the caller allocates the results, A, Bv and C zeroed. */

/* _stage_jacobian: one RK4 stage differentiated, in place */
static inline void seed_stage_jacobian(const double* y, double a, double aH, double H,
                                       double w, double us, double ue, double mu, double bs,
                                       double be, const double* kp, double* kx, double* kv,
                                       double* kh, double* yx, double* yv, double* yh,
                                       double* Sx, double* Sv, double* Sh) {
  double jj[6], d1, d2, g11, g12, g21, g22, den, fu0[2], fu1[2];
  int i, j;
  for (i = 0; i < 4; ++i) {
    for (j = 0; j < 4; ++j) yx[4 * i + j] = aH * kx[4 * i + j];
    yx[4 * i + i] += 1.0;
    for (j = 0; j < 2; ++j) yv[2 * i + j] = aH * kv[2 * i + j];
    yh[i] = a * (kp[i] + H * kh[i]);
  }
  jac_entries(y[0], y[1], y[2], us, ue, mu, jj);
  affine(y[0], y[1], y[2], mu, &d1, &d2, &g11, &g12, &g21, &g22, &den);
  {
    double j00 = jj[0], j01 = jj[1], j02 = jj[2], j10 = jj[3], j11 = jj[4], j12 = jj[5];
    for (j = 0; j < 4; ++j) {
      kx[j] = j00 * yx[j] + j01 * yx[4 + j] + j02 * yx[8 + j];
      kx[4 + j] = j10 * yx[j] + j11 * yx[4 + j] + j12 * yx[8 + j];
      kx[8 + j] = yx[4 + j] - yx[j];
      kx[12 + j] = yx[j];
    }
    fu0[0] = g11 / den * bs;
    fu0[1] = g12 / den * be;
    fu1[0] = g21 / den * bs;
    fu1[1] = g22 / den * be;
    for (j = 0; j < 2; ++j) {
      kv[j] = fu0[j] + j00 * yv[j] + j01 * yv[2 + j] + j02 * yv[4 + j];
      kv[2 + j] = fu1[j] + j10 * yv[j] + j11 * yv[2 + j] + j12 * yv[4 + j];
      kv[4 + j] = yv[2 + j] - yv[j];
      kv[6 + j] = yv[j];
    }
    kh[0] = j00 * yh[0] + j01 * yh[1] + j02 * yh[2];
    kh[1] = j10 * yh[0] + j11 * yh[1] + j12 * yh[2];
    kh[2] = yh[1] - yh[0];
    kh[3] = yh[0];
  }
  for (i = 0; i < 4; ++i) {
    for (j = 0; j < 4; ++j) Sx[4 * i + j] += w * kx[4 * i + j];
    for (j = 0; j < 2; ++j) Sv[2 * i + j] += w * kv[2 * i + j];
    Sh[i] += w * kh[i];
  }
}

/* _step_jacobian: A_k = I + H/6 Sx, Bv_k = H/6 Sv, c_k = (S / 6 + H/6 Sh) / N */
static inline void seed_step_jacobian(int64_t k, int64_t N, double H6, const double* S,
                                      const double* Sx, const double* Sv, const double* Sh,
                                      double* A, double* Bv, double* C) {
  int i, j;
  double* Ak = A + 16 * k;
  double* Bk = Bv + 8 * k;
  for (i = 0; i < 4; ++i) {
    for (j = 0; j < 4; ++j) Ak[4 * i + j] = H6 * Sx[4 * i + j];
    Ak[4 * i + i] += 1.0;
    for (j = 0; j < 2; ++j) Bk[2 * i + j] = H6 * Sv[2 * i + j];
    C[4 * k + i] = (S[i] / 6.0 + H6 * Sh[i]) / (double)N;
  }
}

/* _arm_forward: X (N+1, 4); if jac, A (N, 4, 4), Bv (N, 4, 2), C (N, 4) */
void sto_seed_arm_forward(int64_t N, const double* x0, const double* V, double tf, double mu,
                          double bs, double be, int jac, double* X, double* A, double* Bv,
                          double* C) {
  static const double coef[4] = {0.0, 0.5, 0.5, 1.0};
  static const double wts[4] = {1.0, 2.0, 2.0, 1.0};
  double H = tf / (double)N, H6, y[4], f[4], kp[4] = {0}, kx[16] = {0}, kv[8] = {0},
         kh[4] = {0}, yx[16], yv[8], yh[4], S[4], Sx[16], Sv[8], Sh[4];
  double n1, n2, den;
  int64_t k;
  int st, i;
  H6 = H / 6.0;
  for (i = 0; i < 4; ++i) X[i] = x0[i];
  for (k = 0; k < N; ++k) {
    double us = V[2 * k] * bs, ue = V[2 * k + 1] * be;
    const double* xk = X + 4 * k;
    for (i = 0; i < 4; ++i) S[i] = Sh[i] = 0.0;
    for (i = 0; i < 16; ++i) Sx[i] = 0.0;
    for (i = 0; i < 8; ++i) Sv[i] = 0.0;
    for (st = 0; st < 4; ++st) {
      double a = coef[st], aH = a * H;
      for (i = 0; i < 4; ++i) y[i] = xk[i] + aH * kp[i];
      /* Eqs (1)-(2): accel_kernel */
      accel_sc(y[0], y[1], sin(y[2]), cos(y[2]), us, ue, mu, &f[0], &f[1], &n1, &n2, &den);
      f[2] = y[1] - y[0];                                              /* Eq. (3) */
      f[3] = y[0];                                                     /* Eq. (4) */
      if (jac)
        seed_stage_jacobian(y, a, aH, H, wts[st], us, ue, mu, bs, be, kp, kx, kv, kh, yx, yv,
                            yh, Sx, Sv, Sh);
      for (i = 0; i < 4; ++i) {
        kp[i] = f[i];
        S[i] += wts[st] * f[i];
      }
    }
    for (i = 0; i < 4; ++i) X[4 * (k + 1) + i] = xk[i] + H6 * S[i];
    if (jac) seed_step_jacobian(k, N, H6, S, Sx, Sv, Sh, A, Bv, C);
    for (i = 0; i < 4; ++i) kp[i] = kh[i] = 0.0;
    for (i = 0; i < 16; ++i) kx[i] = 0.0;
    for (i = 0; i < 8; ++i) kv[i] = 0.0;
  }
}
