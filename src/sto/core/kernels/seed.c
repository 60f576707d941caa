/* The loops of the Seed's penalised problem, Eqs (31)-(32), in C: the same operations in
 * the same order as their numba twins in sto/core/kernels/seed_numba.py (each function
 * names its twin), so that every number is the same bit for bit (compiled with
 * -ffp-contract=off, no fast-math: sto.core.kernels.CFLAGS). Arrays are C-contiguous;
 * the caller allocates the results. max(a, b) and min(a, b) are Python's (and numba's):
 * b if b > a (b < a) else a. The least squares of the dual Newton step is LAPACK's
 * dgelsd called as numba's np.linalg.lstsq calls it (numba/_lapack.c, numba_ez_rgelsd:
 * a workspace query, then the solve with rcond = -1), through the same function pointer
 * (scipy.linalg.cython_lapack), passed in by the caller. */
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

static inline double pymax(double a, double b) { return b > a ? b : a; }
static inline double pymin(double a, double b) { return b < a ? b : a; }

/* _influence: Lambda_k = A_k^T Lambda_k+1 from lamN (n, q), overwritten by Lambda_0;
 * Gv (N, m, q), Gt (q,), work (n, q) */
void sto_seed_influence(int64_t N, int64_t n, int64_t m, int64_t q, const double* A,
                        const double* Bv, const double* C, double* lam, double* Gv,
                        double* Gt, double* work) {
  int64_t k, i, j, r;
  for (j = 0; j < q; ++j) Gt[j] = 0.0;
  for (k = N - 1; k >= 0; --k) {
    const double* Ak = A + k * n * n;
    const double* Bk = Bv + k * n * m;
    const double* Ck = C + k * n;
    for (j = 0; j < q; ++j) {
      double acc;
      for (i = 0; i < m; ++i) {
        acc = 0.0;
        for (r = 0; r < n; ++r) acc += Bk[r * m + i] * lam[r * q + j];
        Gv[(k * m + i) * q + j] = acc;
      }
      acc = 0.0;
      for (r = 0; r < n; ++r) acc += Ck[r] * lam[r * q + j];
      Gt[j] += acc;
      for (i = 0; i < n; ++i) {
        acc = 0.0;
        for (r = 0; r < n; ++r) acc += Ak[r * n + i] * lam[r * q + j];
        work[i * q + j] = acc;
      }
    }
    memcpy(lam, work, sizeof(double) * n * q);
  }
}

/* _penalty: L (N,) of Eq. (31) per interval and dJ/dv (N * m,) */
void sto_seed_penalty(int64_t N, int64_t m, const double* V, double tf, double h, double B,
                      double* L, double* g) {
  int64_t k, i;
  double c = tf * h * 4.0 * B;
  for (k = 0; k < N; ++k) {
    const double* v = V + k * m;
    double s = 0.0, d;
    for (i = 1; i < m; ++i) {
      d = v[i] * v[i] - 1.0;
      s += d * d;
    }
    d = v[0] * v[0] - 1.0;
    L[k] = 1.0 + B * (d * d + s);
    for (i = 0; i < m; ++i) {
      d = v[i] * v[i] - 1.0;
      g[k * m + i] = c * v[i] * d;
    }
  }
}

/* _trust_factor */
double sto_seed_trust_factor(int64_t nz, const double* step, double tfz, int64_t nv,
                             double radius, double dv_max, double dtf_max, double dp_max) {
  int64_t i;
  double sv = 0.0, sp = 0.0, r;
  for (i = 0; i < nv; ++i) sv = pymax(sv, fabs(step[i]));
  for (i = nv + 1; i < nz; ++i) sp = pymax(sp, fabs(step[i]));
  r = pymax(1.0, sv / dv_max / radius);
  r = pymax(r, fabs(step[nv]) / (dtf_max * tfz) / radius);
  r = pymax(r, sp / dp_max / radius);
  return 1.0 / r;
}

/* _qp_primal */
static void qp_primal(int64_t nz, int64_t q, const double* G, const double* g,
                      const double* winv, const double* dlo, const double* dhi,
                      const double* mu, double* dz, uint8_t* F) {
  int64_t i, j;
  for (i = 0; i < nz; ++i) {
    double acc = g[i], raw;
    for (j = 0; j < q; ++j) acc += G[j * nz + i] * mu[j];
    raw = -winv[i] * acc;
    F[i] = dlo[i] < raw && raw < dhi[i];
    dz[i] = pymin(pymax(raw, dlo[i]), dhi[i]);
  }
}

/* _qp_dualval */
static double qp_dualval(int64_t nz, int64_t q, const double* G, const double* psi,
                         const double* g, const double* winv, const double* mu,
                         const double* dz, double lam, double* r) {
  int64_t i, j;
  double val = 0.0;
  for (i = 0; i < nz; ++i) val += g[i] * dz[i] + 0.5 * dz[i] * dz[i] / winv[i];
  for (j = 0; j < q; ++j) {
    double acc = psi[j];
    for (i = 0; i < nz; ++i) acc += G[j * nz + i] * dz[i];
    val += mu[j] * acc - 0.5 * lam * mu[j] * mu[j];
    r[j] = acc - lam * mu[j];
  }
  return val;
}

typedef void (*dgelsd_t)(int32_t* m, int32_t* n, int32_t* nrhs, double* a, int32_t* lda,
                         double* b, int32_t* ldb, double* s, double* rcond, int32_t* rank,
                         double* work, int32_t* lwork, int32_t* iwork, int32_t* info);

#define STO_SEED_NONFINITE 1   /* numpy.linalg.LinAlgError, as numba's lstsq raises */
#define STO_SEED_NOCONVERGE 2  /* ValueError: dgelsd's info > 0 */
#define STO_SEED_NOMEM 3
#define STO_SEED_BADARG 4      /* dgelsd's info < 0 (numba: a fatal error) */

/* np.linalg.lstsq(Q, r)[0] as numba computes it: x (q,) from Q (q, q) and r (q,);
 * acpy (q * q), bcpy (q), s (q) are scratch */
static int lstsq_numba(dgelsd_t dgelsd, int64_t q, const double* Q, const double* r,
                       double* x, double* acpy, double* bcpy, double* s) {
  int32_t m = (int32_t)q, n = (int32_t)q, nrhs = 1, lda = (int32_t)q, ldb = (int32_t)q;
  int32_t rank, lwork = -1, iwork_tmp, info = 0;
  double work_tmp, rcond = -1.0, rcond_query = 0.0, *work;
  int32_t* iwork;
  int64_t i, j;
  for (i = 0; i < q * q; ++i)
    if (!isfinite(Q[i])) return STO_SEED_NONFINITE;
  for (i = 0; i < q; ++i)
    if (!isfinite(r[i])) return STO_SEED_NONFINITE;
  for (i = 0; i < q; ++i)
    for (j = 0; j < q; ++j) acpy[i + j * q] = Q[i * q + j]; /* Fortran order */
  for (i = 0; i < q; ++i) bcpy[i] = r[i];
  dgelsd(&m, &n, &nrhs, acpy, &lda, bcpy, &ldb, s, &rcond_query, &rank, &work_tmp, &lwork,
         &iwork_tmp, &info);
  if (info < 0) return STO_SEED_BADARG;
  lwork = (int32_t)(int64_t)work_tmp;
  work = (double*)malloc(sizeof(double) * (size_t)(lwork > 0 ? lwork : 1));
  iwork = (int32_t*)malloc(sizeof(int32_t) * (size_t)(iwork_tmp > 0 ? iwork_tmp : 1));
  if (!work || !iwork) {
    free(work);
    free(iwork);
    return STO_SEED_NOMEM;
  }
  dgelsd(&m, &n, &nrhs, acpy, &lda, bcpy, &ldb, s, &rcond, &rank, work, &lwork, iwork,
         &info);
  free(work);
  free(iwork);
  if (info < 0) return STO_SEED_BADARG;
  if (info > 0) return STO_SEED_NOCONVERGE;
  for (i = 0; i < q; ++i) x[i] = bcpy[i];
  return 0;
}

/* _qp_dual: Newton ascent on the dual; mu (q,) in and out, dz (nz,), F (nz,) out.
 * Returns 0, or a STO_SEED_* code of the least squares (mu, dz, F then undefined). */
int sto_seed_qp_dual(int64_t nz, int64_t q, const double* G, const double* psi,
                     const double* g, const double* winv, const double* dlo,
                     const double* dhi, double* mu, double lam, double* dz, uint8_t* F,
                     void* dgelsd) {
  int64_t i, j, a, b, it, ls;
  double Dv, D1 = 0.0, scale = 1.0, *buf, *r, *dz1, *r1, *mu1, *Q, *dmu, *acpy, *bcpy, *s;
  uint8_t* F1;
  int status = 0;
  qp_primal(nz, q, G, g, winv, dlo, dhi, mu, dz, F);
  if (q == 0) return 0;
  buf = (double*)malloc(sizeof(double) * (size_t)(nz + 6 * q + 2 * q * q));
  F1 = (uint8_t*)malloc((size_t)nz);
  if (!buf || !F1) {
    free(buf);
    free(F1);
    return STO_SEED_NOMEM;
  }
  r = buf;
  r1 = r + q;
  mu1 = r1 + q;
  dmu = mu1 + q;
  bcpy = dmu + q;
  s = bcpy + q;
  Q = s + q;
  acpy = Q + q * q;
  dz1 = acpy + q * q;
  Dv = qp_dualval(nz, q, G, psi, g, winv, mu, dz, lam, r);
  for (j = 0; j < q; ++j) scale = pymax(scale, fabs(psi[j]));
  for (it = 0; it < 60; ++it) {
    double rmax = 0.0, t = 1.0;
    int ok = 0, same;
    for (j = 0; j < q; ++j) rmax = pymax(rmax, fabs(r[j]));
    if (rmax <= 1e-13 * scale) break;
    for (a = 0; a < q; ++a) {
      for (b = 0; b < q; ++b) {
        double acc = 0.0;
        for (i = 0; i < nz; ++i)
          if (F[i]) acc += G[a * nz + i] * winv[i] * G[b * nz + i];
        Q[a * q + b] = acc;
      }
      Q[a * q + a] += lam;
    }
    status = lstsq_numba((dgelsd_t)dgelsd, q, Q, r, dmu, acpy, bcpy, s);
    if (status) break;
    for (ls = 0; ls < 30; ++ls) {
      for (j = 0; j < q; ++j) mu1[j] = mu[j] + t * dmu[j];
      qp_primal(nz, q, G, g, winv, dlo, dhi, mu1, dz1, F1);
      D1 = qp_dualval(nz, q, G, psi, g, winv, mu1, dz1, lam, r1);
      if (D1 >= Dv - 1e-15 * fabs(Dv)) {
        ok = 1;
        break;
      }
      t *= 0.5;
    }
    if (!ok) break;
    same = t == 1.0;
    if (same) {
      for (i = 0; i < nz; ++i) {
        if (F1[i] != F[i]) {
          same = 0;
          break;
        }
      }
    }
    memcpy(mu, mu1, sizeof(double) * q);
    memcpy(dz, dz1, sizeof(double) * nz);
    memcpy(F, F1, (size_t)nz);
    memcpy(r, r1, sizeof(double) * q);
    Dv = D1;
    if (same) break; /* the free set did not change: the Newton step was exact */
  }
  free(buf);
  free(F1);
  return status;
}
