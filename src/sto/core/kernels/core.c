/* The loops of sto.core's solver in C: the same operations in the same order as their
 * numba forms in sto/core/kernels/core_numba.py (each function names its twin), so that
 * every number is the same bit for bit (compiled with -ffp-contract=off, no fast-math:
 * sto.core.kernels.CFLAGS). Arrays are C-contiguous; the caller allocates the results. */
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

/* _schedule_kernel (sto.core.simulate): the arcs of constant control, written to two
 * buffers (one address each for ctypes): fout = times (nsw + 2), signs ((nsw + 1) m),
 * scratch (nsw); iout = ev_i (nsw), order (nsw). Returns 1 where tf or a switch time is
 * NaN (nothing written), else 0. */
int sto_schedule(int64_t nsw, const double* zs, double tf, const int64_t* ev_c, int64_t m,
                 const double* signs0, double* fout, int64_t* iout) {
  double *times = fout, *signs = fout + nsw + 2, *ev_t = signs + (nsw + 1) * m;
  int64_t *ev_i = iout, *order = iout + nsw;
  int64_t i, j, k, r, c;
  if (tf != tf) return 1;
  for (i = 0; i < nsw; ++i) {
    double v = zs[i];
    if (v != v) return 1;
    if (v <= 0.0) v = 0.0;
    if (v >= tf) v = tf;
    ev_t[i] = v;
  }
  for (i = 0; i < nsw; ++i) order[i] = i;
  for (i = 1; i < nsw; ++i) { /* insertion sort, stable */
    k = order[i];
    j = i - 1;
    while (j >= 0 && (ev_t[order[j]] > ev_t[k] ||
                      (ev_t[order[j]] == ev_t[k] && ev_c[order[j]] > ev_c[k]))) {
      order[j + 1] = order[j];
      j -= 1;
    }
    order[j + 1] = k;
  }
  times[0] = 0.0;
  times[nsw + 1] = tf;
  for (c = 0; c < m; ++c) signs[c] = signs0[c];
  for (r = 0; r < nsw; ++r) {
    times[r + 1] = ev_t[order[r]];
    ev_i[r] = ev_c[order[r]];
    for (c = 0; c < m; ++c) {
      double s = signs[r * m + c];
      signs[(r + 1) * m + c] = (c == ev_i[r]) ? -s : s;
    }
  }
  return 0;
}

/* _switching_kernel (sto.core.pontryagin): singular candidates cand (M m + 1, 3) and
 * their count, the two violations of Eq. (21). */
void sto_switching(int64_t M, int64_t m, const double* T, const double* Hu,
                   const double* signs, const double* scale, int64_t nsw, const double* sw_t,
                   const int64_t* sw_c, double tf, double margin, double tol_singular,
                   double min_length, double* cand, int64_t* nc_out, double* viol_out,
                   double* sing_viol_out) {
  int64_t nc = 0, i, k, j, s, c;
  double viol = 0.0, sing_viol = 0.0;
  (void)tf;
  for (i = 0; i < m; ++i) {
    double thr = tol_singular * scale[i];
    k = 0;
    while (k < M) {
      if (fabs(Hu[k * m + i]) < thr) {
        j = k;
        while (j + 1 < M && fabs(Hu[(j + 1) * m + i]) < thr) j += 1;
        if (T[j] - T[k] >= min_length) {
          cand[nc * 3 + 0] = (double)i;
          cand[nc * 3 + 1] = T[k];
          cand[nc * 3 + 2] = T[j];
          nc += 1;
        }
        k = j + 1;
      } else {
        k += 1;
      }
    }
  }
  for (i = 0; i < m; ++i) {
    double best_out = -INFINITY, best_in = -INFINITY;
    int nan_out = 0, nan_in = 0, any_out = 0, any_in = 0;
    for (k = 0; k < M; ++k) {
      int far = 1, inside = 0;
      double a, v;
      for (s = 0; s < nsw; ++s)
        if (sw_c[s] == i && !(fabs(T[k] - sw_t[s]) > margin)) far = 0;
      if (!far) continue;
      for (c = 0; c < nc; ++c)
        if (cand[c * 3] == (double)i && T[k] >= cand[c * 3 + 1] && T[k] <= cand[c * 3 + 2])
          inside = 1;
      a = signs[k * m + i] * Hu[k * m + i];
      v = ((a > 0.0 || a != a) ? a : 0.0) / scale[i];
      if (inside) {
        any_in = 1;
        if (v != v) nan_in = 1;
        else if (v > best_in) best_in = v;
      } else {
        any_out = 1;
        if (v != v) nan_out = 1;
        else if (v > best_out) best_out = v;
      }
    }
    if (any_out && !nan_out && best_out > viol) viol = best_out;
    if (any_in && !nan_in && best_in > sing_viol) sing_viol = best_in;
  }
  *nc_out = nc;
  *viol_out = viol;
  *sing_viol_out = sing_viol;
}

/* _forward_w (sto.core.second_order): W (M, n + 1, nz) and D_M (n, nz) from D0 (n, nz),
 * Sw (M, n + 1, n), dh (M, nz). Returns 1 where out of memory. */
int sto_forward_w(int64_t M, int64_t n, int64_t nz, const double* D0, const double* Sw,
                  const double* dh, double* W, double* DM) {
  int64_t j, i, c, a, n1 = n + 1;
  double *D = malloc(sizeof(double) * (size_t)(n * nz + 1));
  double *Dn = malloc(sizeof(double) * (size_t)(n * nz + 1));
  double* t;
  if (!D || !Dn) {
    free(D);
    free(Dn);
    return 1;
  }
  memcpy(D, D0, sizeof(double) * (size_t)(n * nz));
  for (j = 0; j < M; ++j) {
    const double* S = Sw + j * n1 * n;
    double* Wj = W + j * n1 * nz;
    for (i = 0; i < n; ++i)
      for (c = 0; c < nz; ++c) Wj[i * nz + c] = D[i * nz + c];
    for (c = 0; c < nz; ++c) Wj[n * nz + c] = dh[j * nz + c];
    for (i = 0; i < n; ++i) {
      for (c = 0; c < nz; ++c) Dn[i * nz + c] = S[n * n + i] * dh[j * nz + c];
      for (a = 0; a < n; ++a) {
        double s = S[a * n + i];
        for (c = 0; c < nz; ++c) Dn[i * nz + c] += s * D[a * nz + c];
      }
    }
    t = D;
    D = Dn;
    Dn = t;
  }
  memcpy(DM, D, sizeof(double) * (size_t)(n * nz));
  free(D);
  free(Dn);
  return 0;
}

/* _backward_w (sto.core.second_order): lam (M + 1, n) from lamN (n), Sw (M, n + 1, n). */
void sto_backward_w(int64_t M, int64_t n, const double* lamN, const double* Sw, double* lam) {
  int64_t j, a, i, n1 = n + 1;
  for (i = 0; i < n; ++i) lam[M * n + i] = lamN[i];
  for (j = M - 1; j >= 0; --j) {
    const double* S = Sw + j * n1 * n;
    for (a = 0; a < n; ++a) {
      double acc = 0.0;
      for (i = 0; i < n; ++i) acc += S[a * n + i] * lam[(j + 1) * n + i];
      lam[j * n + a] = acc;
    }
  }
}

/* _node_derivatives_kernel (sto.core.second_order): dh (M, nz), zeroed by the caller. */
void sto_node_derivatives(int64_t M, const int64_t* dtimes, const double* times,
                          const double* T, const int64_t* arc, double tf, int64_t nz,
                          double* dh) {
  int64_t j, a, prev = -1, start, end;
  double prev_grid = 0.0, start_grid, end_grid;
  for (j = 0; j < M; ++j) {
    a = arc[j + 1];
    if (j == 0 || arc[j] != a) {
      start = dtimes[a];
      start_grid = 0.0;
    } else {
      start = prev;
      start_grid = prev_grid;
    }
    if (T[j + 1] == times[a + 1]) {
      end = dtimes[a + 1];
      end_grid = 0.0;
    } else {
      end = -2;
      end_grid = T[j + 1] / tf;
    }
    if (end >= 0) dh[j * nz + end] = 1.0;
    else if (end == -2) dh[j * nz + nz - 1] = end_grid;
    if (start >= 0) dh[j * nz + start] -= 1.0;
    else if (start == -2) dh[j * nz + nz - 1] -= start_grid;
    prev = end;
    prev_grid = end_grid;
  }
}
