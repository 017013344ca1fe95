/* The onboard stack's numerics in C: the arm's CLIK, the whole-body mass properties, the
 * attitude law, the hands' forces, the wrench observer, the health monitor's usual tick, and the
 * stack's whole usual tick on top of them (sam_stack_tick, at the end).
 *
 * samavatar.control.native loads this file's library; the Python code (arm.py's ArmClik.velocity,
 * mass.py's MassModel, base.py, estimation.py, health.py, stack.py) is the readable reference,
 * and tests/test_onboard_native.py holds both equal. The maths follows the reference step by step
 * (the same products, in the same order, no fused multiply-adds) on fixed-size arrays; where the
 * reference would take its rare SVD path (a closed-form solve that is singular, a task with
 * more rows than free joints) the function returns 1 and the caller runs the reference.
 *
 * Plain C99 and libm: no allocation after the handles are made, no I/O, no global state. */

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "health_layout.h" /* written by samavatar.control.native.health_header() */

/* ------------------------------------------------------------------ small linear algebra */

/* C (4x4) = A (4x4) B (4x4), row major */
static void mat4_mul(const double *A, const double *B, double *C) {
  for (int i = 0; i < 4; i++)
    for (int j = 0; j < 4; j++) {
      double s = 0.0;
      for (int k = 0; k < 4; k++) s += A[4 * i + k] * B[4 * k + j];
      C[4 * i + j] = s;
    }
}

/* DH link transform A = K0 + cos(theta) Kc + sin(theta) Ks (each 4x4) */
static void dh(const double *K0, const double *Kc, const double *Ks, double theta, double *A) {
  double c = cos(theta), s = sin(theta);
  for (int k = 0; k < 16; k++) A[k] = K0[k] + c * Kc[k] + s * Ks[k];
}

/* Solve A X = B for X, A (3x3) by LU with partial pivoting, B and X (3 x n), row major.
 * Returns 1 when a pivot is zero or within rounding of it (under 1e-12 of A's largest entry):
 * there numpy's answer is its rounding (or a LinAlgError), and the caller runs the reference. */
static int solve3(const double *A_in, const double *B, int n, double *X) {
  double A[9], top = 0.0;
  int p[3] = {0, 1, 2};
  memcpy(A, A_in, sizeof A);
  for (int k = 0; k < 9; k++)
    if (fabs(A[k]) > top) top = fabs(A[k]);
  for (int j = 0; j < 3; j++) {
    int best = j;
    for (int i = j + 1; i < 3; i++)
      if (fabs(A[3 * i + j]) > fabs(A[3 * best + j])) best = i;
    if (!(fabs(A[3 * best + j]) > 1e-12 * top)) return 1;
    if (best != j) {
      for (int k = 0; k < 3; k++) {
        double t = A[3 * j + k];
        A[3 * j + k] = A[3 * best + k];
        A[3 * best + k] = t;
      }
      int t = p[j];
      p[j] = p[best];
      p[best] = t;
    }
    for (int i = j + 1; i < 3; i++) {
      double l = A[3 * i + j] / A[3 * j + j];
      A[3 * i + j] = l;
      for (int k = j + 1; k < 3; k++) A[3 * i + k] -= l * A[3 * j + k];
    }
  }
  for (int c = 0; c < n; c++) {
    double y[3];
    for (int i = 0; i < 3; i++) {
      double s = B[n * p[i] + c];
      for (int k = 0; k < i; k++) s -= A[3 * i + k] * y[k];
      y[i] = s;
    }
    for (int i = 2; i >= 0; i--) {
      double s = y[i];
      for (int k = i + 1; k < 3; k++) s -= A[3 * i + k] * X[n * k + c];
      X[n * i + c] = s / A[3 * i + i];
    }
  }
  return 0;
}

/* Singular values of a 3 x n matrix (n <= 8), by one-sided Jacobi on its rows; the smallest. */
static double sigma_min_3xn(const double *J, int n) {
  double R[3][8];
  for (int i = 0; i < 3; i++)
    for (int k = 0; k < n; k++) R[i][k] = J[n * i + k];
  for (int sweep = 0; sweep < 60; sweep++) {
    int rotated = 0;
    for (int a = 0; a < 2; a++)
      for (int b = a + 1; b < 3; b++) {
        double aa = 0.0, bb = 0.0, ab = 0.0;
        for (int k = 0; k < n; k++) {
          aa += R[a][k] * R[a][k];
          bb += R[b][k] * R[b][k];
          ab += R[a][k] * R[b][k];
        }
        if (fabs(ab) <= 1e-15 * sqrt(aa * bb) || ab == 0.0) continue;
        rotated = 1;
        double zeta = (bb - aa) / (2.0 * ab);
        double t = (zeta >= 0.0 ? 1.0 : -1.0) / (fabs(zeta) + sqrt(1.0 + zeta * zeta));
        double c = 1.0 / sqrt(1.0 + t * t), s = c * t;
        for (int k = 0; k < n; k++) {
          double x = R[a][k], y = R[b][k];
          R[a][k] = c * x - s * y;
          R[b][k] = s * x + c * y;
        }
      }
    if (!rotated) break;
  }
  double best = INFINITY;
  for (int i = 0; i < 3; i++) {
    double s = 0.0;
    for (int k = 0; k < n; k++) s += R[i][k] * R[i][k];
    s = sqrt(s);
    if (s < best) best = s;
  }
  return best;
}

/* arm.py's weighted_pinv's SVD path for a 3 x n task (n <= 5): with A = J W^-1/2 and its SVD
 * U S V^T, P (n x 3) = W^-1/2 V diag(s / (s^2 + damping^2)) U^T over the singular values above
 * 1e-9 (the rest dropped, as the reference does). The SVD by one-sided Jacobi rotations of A's
 * columns: A V = B with orthogonal columns, s_j = |B_j|, U_j = B_j / s_j. Returns 1 if the
 * rotations do not converge. */
static int svd_pinv3(const double *J, int n, const double *w_inv, double damping, double *P) {
  double B[3][5], V[5][5], wh[5];
  for (int j = 0; j < n; j++) wh[j] = sqrt(w_inv[j]);
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < n; j++) B[i][j] = J[n * i + j] * wh[j];
  for (int a = 0; a < n; a++)
    for (int b = 0; b < n; b++) V[a][b] = a == b ? 1.0 : 0.0;
  int converged = 0;
  for (int sweep = 0; sweep < 60 && !converged; sweep++) {
    converged = 1;
    for (int p = 0; p < n - 1; p++)
      for (int q = p + 1; q < n; q++) {
        double al = 0.0, be = 0.0, ga = 0.0;
        for (int i = 0; i < 3; i++) {
          al += B[i][p] * B[i][p];
          be += B[i][q] * B[i][q];
          ga += B[i][p] * B[i][q];
        }
        if (ga == 0.0 || fabs(ga) <= 1e-15 * sqrt(al * be)) continue;
        converged = 0;
        double zeta = (be - al) / (2.0 * ga);
        double t = (zeta >= 0.0 ? 1.0 : -1.0) / (fabs(zeta) + sqrt(1.0 + zeta * zeta));
        double c = 1.0 / sqrt(1.0 + t * t), sn = c * t;
        for (int i = 0; i < 3; i++) {
          double x = B[i][p], y = B[i][q];
          B[i][p] = c * x - sn * y;
          B[i][q] = sn * x + c * y;
        }
        for (int i = 0; i < n; i++) {
          double x = V[i][p], y = V[i][q];
          V[i][p] = c * x - sn * y;
          V[i][q] = sn * x + c * y;
        }
      }
  }
  if (!converged) return 1;
  double g[5];
  for (int j = 0; j < n; j++) {
    double s2 = 0.0;
    for (int i = 0; i < 3; i++) s2 += B[i][j] * B[i][j];
    double sv = sqrt(s2);
    g[j] = sv > 1e-9 ? (sv / (sv * sv + damping * damping)) / sv : 0.0; /* gain / s: U_j = B_j / s */
  }
  for (int k = 0; k < n; k++)
    for (int i = 0; i < 3; i++) {
      double acc = 0.0;
      for (int j = 0; j < n; j++) acc += (wh[k] * V[k][j]) * g[j] * B[i][j];
      P[3 * k + i] = acc;
    }
  return 0;
}

/* arm.py's weighted_pinv for a 3 x n task: the closed form P (n x 3) =
 * (solve(J W^-1 J^T + damping^2 I, J W^-1))^T where the reference uses it (n > 3, or n == 3 with
 * damping), else the SVD path. Returns 1 where the closed form's solve is singular to rounding
 * (the reference then answers with that solve's rounding, which C cannot reproduce). */
static int wpinv3(const double *J, int n, const double *w_inv, double damping, double *P) {
  if (n < 3 || (n == 3 && !(damping > 0.0))) return svd_pinv3(J, n, w_inv, damping, P);
  double JW[3 * 8], A[9], X[3 * 8];
  for (int i = 0; i < 3; i++)
    for (int k = 0; k < n; k++) JW[n * i + k] = J[n * i + k] * w_inv[k];
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 3; j++) {
      double s = 0.0;
      for (int k = 0; k < n; k++) s += JW[n * i + k] * J[n * j + k];
      A[3 * i + j] = s;
    }
  double d2 = damping * damping;
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 3; j++) A[3 * i + j] += d2 * (i == j ? 1.0 : 0.0);
  if (solve3(A, JW, n, X)) return 1;
  for (int i = 0; i < 3; i++)
    for (int k = 0; k < n; k++) {
      if (!isfinite(X[n * i + k])) return 1;
      P[3 * k + i] = X[n * i + k];
    }
  return 0;
}

/* ------------------------------------------------------------------------------ the CLIK */

#define DQ_EPS 1e-12 /* arm.py's DQ_EPS */

typedef struct {
  double theta0[5], K0[5][16], Kc[5][16], Ks[5][16];
  double q_min[5], q_max[5];
  double k_position, k_orientation, sigma_blend, w1_far, w1_singular, sigma_damp, damping_max;
  double limit_margin, max_joint_speed;
} sam_clik;

/* consts: theta0 (5), K0, Kc, Ks (5 x 16 each), q_min (5), q_max (5), then the nine gains in the
 * struct's order: 264 doubles. */
void *sam_clik_new(const double *c) {
  sam_clik *h = calloc(1, sizeof *h);
  if (!h) return NULL;
  memcpy(h->theta0, c, 5 * sizeof(double));
  memcpy(h->K0, c + 5, 80 * sizeof(double));
  memcpy(h->Kc, c + 85, 80 * sizeof(double));
  memcpy(h->Ks, c + 165, 80 * sizeof(double));
  memcpy(h->q_min, c + 245, 5 * sizeof(double));
  memcpy(h->q_max, c + 250, 5 * sizeof(double));
  const double *g = c + 255;
  h->k_position = g[0];
  h->k_orientation = g[1];
  h->sigma_blend = g[2];
  h->w1_far = g[3];
  h->w1_singular = g[4];
  h->sigma_damp = g[5];
  h->damping_max = g[6];
  h->limit_margin = g[7];
  h->max_joint_speed = g[8];
  return h;
}

void sam_free(void *h) { free(h); }

/* dq (n) of the task-priority solve (arm.py's ArmClik._prioritised) on the active columns. */
static int prioritised(const sam_clik *h, const double *J, int n, const double *w_inv, double lam, const double *e,
                       double *dq) {
  double Jp[3 * 5], Jo[3 * 5], P[5 * 3], N[5 * 5], JoN[3 * 5], P2[5 * 3], NP2[5 * 3], ones[5], r[3], dq1[5];
  for (int i = 0; i < 3; i++)
    for (int k = 0; k < n; k++) {
      Jp[n * i + k] = J[n * i + k];
      Jo[n * i + k] = J[n * (i + 3) + k];
    }
  if (wpinv3(Jp, n, w_inv, lam, P)) return 1;
  for (int k = 0; k < n; k++) {
    double s = 0.0;
    for (int i = 0; i < 3; i++) s += P[3 * k + i] * e[i];
    dq1[k] = s;
  }
  for (int a = 0; a < n; a++)
    for (int b = 0; b < n; b++) {
      double s = 0.0;
      for (int i = 0; i < 3; i++) s += P[3 * a + i] * Jp[n * i + b];
      N[n * a + b] = -s;
    }
  for (int a = 0; a < n; a++) N[n * a + a] += 1.0;
  for (int i = 0; i < 3; i++)
    for (int b = 0; b < n; b++) {
      double s = 0.0;
      for (int k = 0; k < n; k++) s += Jo[n * i + k] * N[n * k + b];
      JoN[n * i + b] = s;
    }
  for (int k = 0; k < n; k++) ones[k] = 1.0;
  if (wpinv3(JoN, n, ones, h->damping_max, P2)) return 1;
  for (int i = 0; i < 3; i++) {
    double s = 0.0;
    for (int k = 0; k < n; k++) s += Jo[n * i + k] * dq1[k];
    r[i] = e[3 + i] - s;
  }
  for (int a = 0; a < n; a++)
    for (int i = 0; i < 3; i++) {
      double s = 0.0;
      for (int k = 0; k < n; k++) s += N[n * a + k] * P2[3 * k + i];
      NP2[3 * a + i] = s;
    }
  for (int a = 0; a < n; a++) {
    double s = 0.0;
    for (int i = 0; i < 3; i++) s += NP2[3 * a + i] * r[i];
    dq[a] = dq1[a] + s;
  }
  return 0;
}

/* DHChain.forward: the pose (4x4, row major) of the arm's last frame at q (5), in its base frame */
void sam_clik_pose(const void *handle, const double *q, double *T_out) {
  const sam_clik *h = handle;
  double T[16], A[16], B[16];
  memset(T, 0, sizeof T);
  T[0] = T[5] = T[10] = T[15] = 1.0;
  for (int i = 0; i < 5; i++) {
    dh(h->K0[i], h->Kc[i], h->Ks[i], h->theta0[i] + q[i], A);
    mat4_mul(T, A, B);
    memcpy(T, B, sizeof T);
  }
  memcpy(T_out, T, sizeof T);
}

/* ArmClik.velocity: q (5), x_d (3), R_d (3x3, row major; read when pose), pose (0 or 1).
 * Writes dq (5) and diag = (sigma_min, w1, damping). Returns 0, or 1: run the reference. */
int sam_clik_velocity(const void *handle, const double *q, const double *xd, const double *Rd, int pose, double *dq,
                      double *diag) {
  const sam_clik *h = handle;
  double T[6][16], A[16];
  memset(T[0], 0, sizeof T[0]);
  T[0][0] = T[0][5] = T[0][10] = T[0][15] = 1.0;
  for (int i = 0; i < 5; i++) {
    dh(h->K0[i], h->Kc[i], h->Ks[i], h->theta0[i] + q[i], A);
    mat4_mul(T[i], A, T[i + 1]);
  }
  const double *Te = T[5];
  /* the geometric Jacobian, rows [linear; angular], columns z_i x (p_n - p_i); z_i */
  double J[6 * 5];
  for (int i = 0; i < 5; i++) {
    double z[3] = {T[i][2], T[i][6], T[i][10]};
    double d[3] = {Te[3] - T[i][3], Te[7] - T[i][7], Te[11] - T[i][11]};
    J[5 * 0 + i] = z[1] * d[2] - z[2] * d[1];
    J[5 * 1 + i] = z[2] * d[0] - z[0] * d[2];
    J[5 * 2 + i] = z[0] * d[1] - z[1] * d[0];
    J[5 * 3 + i] = z[0];
    J[5 * 4 + i] = z[1];
    J[5 * 5 + i] = z[2];
  }
  double e[6];
  e[0] = h->k_position * (xd[0] - Te[3]);
  e[1] = h->k_position * (xd[1] - Te[7]);
  e[2] = h->k_position * (xd[2] - Te[11]);
  double sigma = sigma_min_3xn(J, 5);
  if (pose) {
    /* 0.5 sum_i r_i x r_di over the columns r_i of R and r_di of R_d */
    double o[3] = {0.0, 0.0, 0.0};
    for (int c = 0; c < 3; c++) {
      double a0 = Te[c], a1 = Te[4 + c], a2 = Te[8 + c];
      double b0 = Rd[c], b1 = Rd[3 + c], b2 = Rd[6 + c];
      o[0] += a1 * b2 - a2 * b1;
      o[1] += a2 * b0 - a0 * b2;
      o[2] += a0 * b1 - a1 * b0;
    }
    for (int i = 0; i < 3; i++) e[3 + i] = h->k_orientation * (0.5 * o[i]);
  }
  double w1 = h->w1_far;
  if (sigma < h->sigma_blend) {
    double s = (sigma > 0.0 ? sigma : 0.0) / h->sigma_blend;
    w1 = h->w1_singular + (h->w1_far - h->w1_singular) * s;
  }
  double lam = 0.0;
  if (sigma < h->sigma_damp) {
    double r = sigma / h->sigma_damp;
    lam = h->damping_max * sqrt(1.0 - r * r);
  }
  diag[0] = sigma;
  diag[1] = w1;
  diag[2] = lam;
  double w_inv[5] = {1.0 / w1, 1.0, 1.0, 1.0, 1.0};
  int active[5] = {1, 1, 1, 1, 1};
  int rows = pose ? 6 : 3;
  for (int k = 0; k < 5; k++) dq[k] = 0.0;
  for (int it = 0; it < 5; it++) {
    int idx[5], n = 0;
    for (int k = 0; k < 5; k++)
      if (active[k]) idx[n++] = k;
    double Ja[6 * 5], wa[5], sol[5];
    for (int i = 0; i < rows; i++)
      for (int a = 0; a < n; a++) Ja[n * i + a] = J[5 * i + idx[a]];
    for (int a = 0; a < n; a++) wa[a] = w_inv[idx[a]];
    if (pose) {
      if (prioritised(h, Ja, n, wa, lam, e, sol)) return 1;
    } else {
      double P[5 * 3];
      if (wpinv3(Ja, n, wa, lam, P)) return 1;
      for (int a = 0; a < n; a++) {
        double s = 0.0;
        for (int i = 0; i < 3; i++) s += P[3 * a + i] * e[i];
        sol[a] = s;
      }
    }
    for (int k = 0; k < 5; k++) dq[k] = 0.0;
    for (int a = 0; a < n; a++) dq[idx[a]] = sol[a];
    double m = h->limit_margin;
    int any = 0;
    for (int k = 0; k < 5; k++) {
      int blocked = active[k] && ((q[k] <= h->q_min[k] + m && dq[k] < -DQ_EPS) || (q[k] >= h->q_max[k] - m && dq[k] > DQ_EPS));
      if (blocked) {
        active[k] = 0;
        any = 1;
      }
    }
    if (!any) break;
    int left = 0;
    for (int k = 0; k < 5; k++) left += active[k];
    if (!left) {
      for (int k = 0; k < 5; k++) dq[k] = 0.0;
      return 0;
    }
  }
  double top = 0.0;
  for (int k = 0; k < 5; k++)
    if (fabs(dq[k]) > top) top = fabs(dq[k]);
  if (top > h->max_joint_speed)
    for (int k = 0; k < 5; k++) dq[k] *= h->max_joint_speed / top;
  for (int k = 0; k < 5; k++)
    if (!isfinite(dq[k])) return 1;
  return 0;
}

/* --------------------------------------------------------------- whole-body mass properties */

#define MAX_BODIES 32
#define MAX_JOINTS 16

typedef struct {
  int n_bodies, n_joints, n_frames, n_chains;
  int chain_slot[4], chain_joint[4], chain_n[4];
  double mount[4][16];
  double theta0[MAX_JOINTS], K0[MAX_JOINTS][16], Kc[MAX_JOINTS][16], Ks[MAX_JOINTS][16];
  int frame_index[MAX_BODIES];
  double mass[MAX_BODIES], com_local[MAX_BODIES][3], Ic[MAX_BODIES][9], total;
} sam_mass;

/* ints: n_bodies, n_joints, n_chains, then per chain (slot, joint, n), then frame_index
 * (n_bodies). doubles: mounts (n_chains x 16), theta0 (n_joints), K0, Kc, Ks (n_joints x 16
 * each), masses (n_bodies), com_local (n_bodies x 3), central inertias (n_bodies x 9), total. */
void *sam_mass_new(const int *ints, const double *d) {
  int nb = ints[0], nj = ints[1], nc = ints[2];
  if (nb < 1 || nb > MAX_BODIES || nj < 0 || nj > MAX_JOINTS || nc < 0 || nc > 4) return NULL;
  sam_mass *h = calloc(1, sizeof *h);
  if (!h) return NULL;
  h->n_bodies = nb;
  h->n_joints = nj;
  h->n_chains = nc;
  int slots = 1;
  for (int c = 0; c < nc; c++) {
    h->chain_slot[c] = ints[3 + 3 * c];
    h->chain_joint[c] = ints[4 + 3 * c];
    h->chain_n[c] = ints[5 + 3 * c];
    slots += h->chain_n[c] + 1;
  }
  h->n_frames = slots;
  for (int b = 0; b < nb; b++) h->frame_index[b] = ints[3 + 3 * nc + b];
  const double *p = d;
  memcpy(h->mount, p, (size_t)nc * 16 * sizeof(double));
  p += nc * 16;
  memcpy(h->theta0, p, (size_t)nj * sizeof(double));
  p += nj;
  memcpy(h->K0, p, (size_t)nj * 16 * sizeof(double));
  p += nj * 16;
  memcpy(h->Kc, p, (size_t)nj * 16 * sizeof(double));
  p += nj * 16;
  memcpy(h->Ks, p, (size_t)nj * 16 * sizeof(double));
  p += nj * 16;
  memcpy(h->mass, p, (size_t)nb * sizeof(double));
  p += nb;
  memcpy(h->com_local, p, (size_t)nb * 3 * sizeof(double));
  p += nb * 3;
  memcpy(h->Ic, p, (size_t)nb * 9 * sizeof(double));
  p += nb * 9;
  h->total = p[0];
  return h;
}

int sam_mass_frame_count(const void *handle) { return ((const sam_mass *)handle)->n_frames; }

/* MassModel.frames: F (n_frames x 16): identity, then each chain's frames 0..n in {B}. */
void sam_mass_frames(const void *handle, const double *q, double *F) {
  const sam_mass *h = handle;
  memset(F, 0, 16 * sizeof(double));
  F[0] = F[5] = F[10] = F[15] = 1.0;
  double A[16];
  for (int c = 0; c < h->n_chains; c++) {
    int slot = h->chain_slot[c], j0 = h->chain_joint[c];
    memcpy(F + 16 * slot, h->mount[c], 16 * sizeof(double));
    for (int i = 0; i < h->chain_n[c]; i++) {
      int j = j0 + i;
      dh(h->K0[j], h->Kc[j], h->Ks[j], h->theta0[j] + q[j], A);
      mat4_mul(F + 16 * (slot + i), A, F + 16 * (slot + i + 1));
    }
  }
}

/* MassModel.evaluate on frames F: out = com (3), inertia about O' (9), about the CoM (9). */
void sam_mass_evaluate(const void *handle, const double *F, double *out) {
  const sam_mass *h = handle;
  double c[3] = {0.0, 0.0, 0.0}, I[9] = {0}, S[9] = {0}, mpp = 0.0;
  for (int b = 0; b < h->n_bodies; b++) {
    const double *T = F + 16 * h->frame_index[b];
    double R[9] = {T[0], T[1], T[2], T[4], T[5], T[6], T[8], T[9], T[10]};
    double p[3];
    for (int i = 0; i < 3; i++)
      p[i] = R[3 * i] * h->com_local[b][0] + R[3 * i + 1] * h->com_local[b][1] + R[3 * i + 2] * h->com_local[b][2] +
             T[4 * i + 3];
    double mp[3] = {h->mass[b] * p[0], h->mass[b] * p[1], h->mass[b] * p[2]};
    for (int i = 0; i < 3; i++) c[i] += mp[i];
    mpp += mp[0] * p[0] + mp[1] * p[1] + mp[2] * p[2];
    /* R Ic R^T */
    double RI[9];
    for (int i = 0; i < 3; i++)
      for (int j = 0; j < 3; j++) {
        double s = 0.0;
        for (int k = 0; k < 3; k++) s += R[3 * i + k] * h->Ic[b][3 * k + j];
        RI[3 * i + j] = s;
      }
    for (int i = 0; i < 3; i++)
      for (int j = 0; j < 3; j++) {
        double s = 0.0;
        for (int k = 0; k < 3; k++) s += RI[3 * i + k] * R[3 * j + k];
        I[3 * i + j] += s;
        S[3 * i + j] += mp[i] * p[j];
      }
  }
  for (int i = 0; i < 3; i++) c[i] /= h->total;
  double IO[9], cc = c[0] * c[0] + c[1] * c[1] + c[2] * c[2];
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 3; j++) IO[3 * i + j] = I[3 * i + j] + ((i == j ? mpp : 0.0) - S[3 * i + j]);
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 3; j++) {
      double sym = 0.5 * (IO[3 * i + j] + IO[3 * j + i]);
      out[3 + 3 * i + j] = sym;
    }
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 3; j++)
      out[12 + 3 * i + j] = out[3 + 3 * i + j] - h->total * ((i == j ? cc : 0.0) - c[i] * c[j]);
  out[0] = c[0];
  out[1] = c[1];
  out[2] = c[2];
}

/* --------------------------------------------------------------- the hands' contact forces */

/* Eigenvalues of a symmetric 3x3 matrix by cyclic Jacobi rotations; the smallest. */
static double eig_min_sym3(const double *S) {
  double A[3][3];
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 3; j++) A[i][j] = S[3 * i + j];
  for (int sweep = 0; sweep < 50; sweep++) {
    double off = fabs(A[0][1]) + fabs(A[0][2]) + fabs(A[1][2]);
    double diag = fabs(A[0][0]) + fabs(A[1][1]) + fabs(A[2][2]);
    if (off <= 1e-18 * diag || off == 0.0) break;
    for (int p = 0; p < 2; p++)
      for (int q = p + 1; q < 3; q++) {
        if (A[p][q] == 0.0) continue;
        double theta = (A[q][q] - A[p][p]) / (2.0 * A[p][q]);
        double t = (theta >= 0.0 ? 1.0 : -1.0) / (fabs(theta) + sqrt(theta * theta + 1.0));
        double c = 1.0 / sqrt(t * t + 1.0), s = t * c;
        for (int k = 0; k < 3; k++) { /* A = G^T A G, columns then rows */
          double akp = A[k][p], akq = A[k][q];
          A[k][p] = c * akp - s * akq;
          A[k][q] = s * akp + c * akq;
        }
        for (int k = 0; k < 3; k++) {
          double apk = A[p][k], aqk = A[q][k];
          A[p][k] = c * apk - s * aqk;
          A[q][k] = s * apk + c * aqk;
        }
      }
  }
  double m = A[0][0];
  if (A[1][1] < m) m = A[1][1];
  if (A[2][2] < m) m = A[2][2];
  return m;
}

typedef struct {
  int slots[2][6];               /* each arm's frames 0..5 in the mass model's frame array */
  double mass[5], com_local[5][3], mass_beyond[5], K[5], F[5][6];
  double min_n;                  /* hand_localise_min_n */
  /* HandForceEstimator.update's figures: the grasp point's z, the fingers' bases (x, spread),
   * phalanx, pad radius, full curl, localise (0/1), the filter's alpha, hand_min_sigma_m, g */
  double contact_z, base_x, spread, phalanx, pad, curl, localise, alpha, min_sigma, g;
} sam_hands;

/* ints: slots (2 x 6). doubles: masses (5), com_local (5 x 3), mass_beyond (5), K (5),
 * F (5 x 6), min_n, then update's figures (10, in sam_hands' order): 71 doubles. */
void *sam_hands_new(const int *ints, const double *d) {
  sam_hands *h = calloc(1, sizeof *h);
  if (!h) return NULL;
  memcpy(h->slots, ints, sizeof h->slots);
  memcpy(h->mass, d, 5 * sizeof(double));
  memcpy(h->com_local, d + 5, 15 * sizeof(double));
  memcpy(h->mass_beyond, d + 20, 5 * sizeof(double));
  memcpy(h->K, d + 25, 5 * sizeof(double));
  memcpy(h->F, d + 30, 30 * sizeof(double));
  h->min_n = d[60];
  memcpy(&h->contact_z, d + 61, 10 * sizeof(double));
  return h;
}

/* HandForceEstimator.static_forces on the mass model's frames F: q_lb (12), q_m (>= 12), g_B (3),
 * local (2 x nk x 3: the candidate points in each palm frame, nk <= 4; nk > 1: localise).
 * out: f (2 x 3), sigma (2), points (2 x 3). Returns 1 where a solve is singular. */
int sam_hands_static(const void *handle, const double *Fr, const double *q_lb, const double *qm, const double *g,
                     const double *local, int nk, double *out) {
  const sam_hands *h = handle;
  if (nk < 1 || nk > 4) return 1;
  for (int s = 0; s < 2; s++) {
    const double *T[6];
    for (int k = 0; k < 6; k++) T[k] = Fr + 16 * h->slots[s][k];
    double z[5][3], o[5][3], pl[5][3], b[5];
    for (int j = 0; j < 5; j++)
      for (int i = 0; i < 3; i++) {
        z[j][i] = T[j][4 * i + 2];
        o[j][i] = T[j][4 * i + 3];
      }
    for (int k = 0; k < 5; k++) {
      const double *A = T[k + 1];
      for (int i = 0; i < 3; i++)
        pl[k][i] = A[4 * i] * h->com_local[k][0] + A[4 * i + 1] * h->com_local[k][1] +
                   A[4 * i + 2] * h->com_local[k][2] + A[4 * i + 3];
    }
    /* tau = K (F q_m - q_a); S_j = sum_k>=j m_k p_k; G_j = z_j . ((S_j - M_j o_j) x g) */
    double S[3] = {0.0, 0.0, 0.0}, Sj[5][3];
    for (int k = 4; k >= 0; k--) {
      for (int i = 0; i < 3; i++) S[i] += h->mass[k] * pl[k][i];
      for (int i = 0; i < 3; i++) Sj[k][i] = S[i];
    }
    for (int j = 0; j < 5; j++) {
      double fq = 0.0;
      for (int m = 0; m < 6; m++) fq += qm[6 * s + m] * h->F[j][m];
      double tau = h->K[j] * (fq - q_lb[5 * s + j]);
      double a[3];
      for (int i = 0; i < 3; i++) a[i] = Sj[j][i] - h->mass_beyond[j] * o[j][i];
      double x[3] = {a[1] * g[2] - a[2] * g[1], a[2] * g[0] - a[0] * g[2], a[0] * g[1] - a[1] * g[0]};
      b[j] = tau + (z[j][0] * x[0] + z[j][1] * x[1] + z[j][2] * x[2]);
    }
    const double *palm = T[5];
    double best_cost = INFINITY, f_best[3] = {0}, p_best[3] = {0}, JJ_best[9] = {0};
    double f0sq = 0.0;
    int best = 0;
    for (int c = 0; c < nk; c++) {
      const double *l = local + 3 * (nk * s + c);
      double pt[3], C[5][3], JJ[9], rhs[3], f[3];
      for (int i = 0; i < 3; i++) pt[i] = palm[4 * i] * l[0] + palm[4 * i + 1] * l[1] + palm[4 * i + 2] * l[2] + palm[4 * i + 3];
      for (int j = 0; j < 5; j++) {
        double d[3] = {pt[0] - o[j][0], pt[1] - o[j][1], pt[2] - o[j][2]};
        C[j][0] = z[j][1] * d[2] - z[j][2] * d[1];
        C[j][1] = z[j][2] * d[0] - z[j][0] * d[2];
        C[j][2] = z[j][0] * d[1] - z[j][1] * d[0];
      }
      for (int i = 0; i < 3; i++) {
        for (int k = 0; k < 3; k++) {
          double acc = 0.0;
          for (int j = 0; j < 5; j++) acc += C[j][i] * C[j][k];
          JJ[3 * i + k] = acc;
        }
        double acc = 0.0;
        for (int j = 0; j < 5; j++) acc += C[j][i] * b[j];
        rhs[i] = acc;
      }
      double A[9];
      for (int k = 0; k < 9; k++) A[k] = JJ[k] + (k % 4 == 0 ? 1e-6 : 0.0);
      if (solve3(A, rhs, 1, f)) return 1;
      for (int i = 0; i < 3; i++) f[i] = -f[i];
      double cost = 0.0;
      for (int j = 0; j < 5; j++) {
        double r = C[j][0] * f[0] + C[j][1] * f[1] + C[j][2] * f[2] + b[j];
        cost += r * r;
      }
      if (c == 0) {
        f0sq = f[0] * f[0] + f[1] * f[1] + f[2] * f[2];
        memcpy(f_best, f, sizeof f);
        memcpy(p_best, pt, sizeof pt);
        memcpy(JJ_best, JJ, sizeof JJ);
      }
      if (nk > 1 && f0sq >= h->min_n * h->min_n && cost < best_cost) {
        best_cost = cost;
        best = c;
        memcpy(f_best, f, sizeof f);
        memcpy(p_best, pt, sizeof pt);
        memcpy(JJ_best, JJ, sizeof JJ);
      }
    }
    (void)best;
    double ev = eig_min_sym3(JJ_best);
    for (int i = 0; i < 3; i++) {
      out[3 * s + i] = f_best[i];
      out[8 + 3 * s + i] = p_best[i];
    }
    out[6 + s] = sqrt(ev > 0.0 ? ev : 0.0);
  }
  return 0;
}

static int finite_all(const double *x, int n);

/* HandForceEstimator.update on the mass model's frames Fr, for readings already known finite.
 * in (38): R_WB (9, row major), q_lb (12), q_m (12), closure (2), has_closure (0/1), arms_ok (2).
 * st (8): each arm's filtered force (2 x 3), whether it has one (2: 1 after a call that read it);
 * updated. out (28): force_B (2 x 3), force_W (2 x 3; each arm's rows written only where it was
 * read), palm_B (2 x 3: where each is taken to act), valid (2), sigma (2), and the valid palms'
 * torque about O' (3) and force (3): contact_torque_B and contact_force_W.
 * Returns 1 (nothing changed) where a reading is not finite or a solve is singular: the
 * reference decides. */
int sam_hands_update(const void *handle, const double *Fr, const double *in, double *st, double *out) {
  const sam_hands *h = handle;
  const double *R = in, *q = in + 9, *qm = in + 21, *closure = in + 33;
  int has_closure = in[35] != 0.0;
  double g[3], local[2 * 4 * 3] = {0}, stat[14];
  if (!finite_all(in, has_closure ? 35 : 33)) return 1; /* the reference reads such readings as 0 */
  for (int i = 0; i < 3; i++) g[i] = R[i] * 0.0 + R[3 + i] * 0.0 + R[6 + i] * -h->g; /* R^T (0, 0, -g) */
  int nk = 1;
  if (has_closure && h->localise != 0.0) { /* contact_candidates */
    nk = 4;
    double bases[3][2] = {{h->base_x, h->spread}, {h->base_x, -h->spread}, {-h->base_x, 0.0}};
    for (int s = 0; s < 2; s++) {
      double c = closure[s] < 0.0 ? 0.0 : (closure[s] > 1.0 ? 1.0 : closure[s]);
      double a = h->curl * c, s1 = sin(a), c1 = cos(a), s2 = sin(2 * a), c2 = cos(2 * a);
      double *l = local + 12 * s;
      l[2] = h->contact_z;
      for (int k = 0; k < 3; k++) {
        double inward = bases[k][0] > 0.0 ? -1.0 : 1.0;
        l[3 * (k + 1)] = bases[k][0] + inward * (h->phalanx * (s1 + s2) + h->pad * s2);
        l[3 * (k + 1) + 1] = bases[k][1];
        l[3 * (k + 1) + 2] = h->phalanx * (c1 + c2) + h->pad * c2;
      }
    }
  } else {
    local[2] = h->contact_z;
    local[5] = h->contact_z;
  }
  if (sam_hands_static(handle, Fr, q, qm, g, local, nk, stat)) return 1;
  double torque[3] = {0.0, 0.0, 0.0}, force[3] = {0.0, 0.0, 0.0};
  for (int s = 0; s < 2; s++) {
    double *fs = st + 3 * s, *pb = stat + 8 + 3 * s;
    const double *fb = stat + 3 * s;
    for (int i = 0; i < 3; i++) out[12 + 3 * s + i] = pb[i];
    out[20 + s] = stat[6 + s];
    int finite = isfinite(fb[0]) && isfinite(fb[1]) && isfinite(fb[2]);
    if (in[36 + s] == 0.0 || !finite) {
      st[6 + s] = 0.0;
      out[18 + s] = 0.0;
      continue; /* its force_B, force_W rows are not written: the caller's keep their last values */
    }
    for (int i = 0; i < 3; i++) fs[i] = st[6 + s] != 0.0 ? fs[i] + h->alpha * (fb[i] - fs[i]) : fb[i];
    st[6 + s] = 1.0;
    for (int i = 0; i < 3; i++) {
      out[3 * s + i] = fs[i];
      out[6 + 3 * s + i] = R[3 * i] * fs[0] + R[3 * i + 1] * fs[1] + R[3 * i + 2] * fs[2];
    }
    out[18 + s] = stat[6 + s] >= h->min_sigma ? 1.0 : 0.0;
  }
  for (int s = 0; s < 2; s++) {
    if (out[18 + s] == 0.0) continue;
    const double *pb = out + 12 + 3 * s, *fb = out + 3 * s, *fw = out + 6 + 3 * s;
    torque[0] += pb[1] * fb[2] - pb[2] * fb[1];
    torque[1] += pb[2] * fb[0] - pb[0] * fb[2];
    torque[2] += pb[0] * fb[1] - pb[1] * fb[0];
    for (int i = 0; i < 3; i++) force[i] += fw[i];
  }
  for (int i = 0; i < 3; i++) {
    out[22 + i] = torque[i];
    out[25 + i] = force[i];
  }
  return 0;
}

/* ------------------------------------------------------------- the wrench observer's core */

/* WrenchObserver.update, one tick after its command queue (estimation.py: the rotors' lag, the
 * lumped model and residual, _publish's filters). in (53): R (9), v_W (3), w_B (3), m, c (3),
 * I (9), tether, the flown command (thrust [N], roll rate, pitch rate), l_B (3), g, dt, K (6),
 * b (2), alpha (the rotors' lag per tick), fluct, slow, the tether filter's coefficient, the hands'
 * torque (3), has_hands (0/1), then (for _estimate) the hands' force (3, zero: none), max_force,
 * max_torque, the settling time 3 / min K: 59. st (77): has_p0, p0 (6), acc (6), prev_M (36), r (6), has_lag,
 * thrust, moment (2), mean (6), var (6), slow torque (3), has_tlp, tether_lp, running_s; updated.
 * out (28): r (6), its sd (6), slow torque (3), tether_lp, running_s, and the estimate's com_error
 * (3), lift, hands' torque (3), hands' force (3), valid (0/1). Returns 1 on the first tick (p0
 * taken, nothing published), 2 if the residual is not finite (the caller resets), 0 else. */
int sam_observer_step(const double *in, double *st, double *out) {
  const double *R = in, *v = in + 9, *w = in + 12, *c = in + 16, *I = in + 19;
  double m = in[15], tether = in[28], l3 = in[34], g = in[35], dt = in[36];
  const double *K = in + 37, *bgain = in + 43; /* in[32], in[33]: l_B's x and y, zero */
  double alpha = in[45];
  /* the rotors' lag on the flown command: M = b (w_d - w) */
  double *lag = st + 55, *mom2 = st + 57;
  double mc[2] = {bgain[0] * (in[30] - w[0]), bgain[1] * (in[31] - w[1])};
  if (lag[0] == 0.0) {
    lag[0] = 1.0;
    lag[1] = in[29];
    mom2[0] = mc[0];
    mom2[1] = mc[1];
  } else {
    lag[1] += alpha * (in[29] - lag[1]);
    mom2[0] += alpha * (mc[0] - mom2[0]);
    mom2[1] += alpha * (mc[1] - mom2[1]);
  }
  double thrust = lag[1];
  /* M = [m I, -m R S(c); m S(c) R^T, I_B] */
  double Sc[9] = {0.0, -c[2], c[1], c[2], 0.0, -c[0], -c[1], c[0], 0.0};
  double M[36] = {0};
  for (int i = 0; i < 3; i++) M[6 * i + i] = m;
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 3; j++) {
      double a = 0.0, b = 0.0; /* (-m R) S(c) and (m S(c)) R^T, as numpy evaluates them */
      for (int k = 0; k < 3; k++) {
        a += (-m * R[3 * i + k]) * Sc[3 * k + j];
        b += (m * Sc[3 * i + k]) * R[3 * j + k];
      }
      M[6 * i + 3 + j] = a;
      M[6 * (3 + i) + j] = b;
      M[6 * (3 + i) + 3 + j] = I[3 * i + j];
    }
  double nu[6] = {v[0], v[1], v[2], w[0], w[1], w[2]}, mom[6];
  for (int i = 0; i < 6; i++) {
    double a = 0.0;
    for (int k = 0; k < 6; k++) a += M[6 * i + k] * nu[k];
    mom[i] = a;
  }
  double up[3] = {R[6], R[7], R[8]};
  double W[6];
  for (int i = 0; i < 3; i++) W[i] = thrust * R[3 * i + 2];
  W[2] += tether - m * g;
  /* tau = moment (x, y) + l x (T up) - c x (m g up), l = (0, 0, l3) */
  double tu[3] = {tether * up[0], tether * up[1], tether * up[2]};
  double gu[3] = {m * g * up[0], m * g * up[1], m * g * up[2]};
  double lx[3] = {-l3 * tu[1], l3 * tu[0], 0.0};
  double cx[3] = {c[1] * gu[2] - c[2] * gu[1], c[2] * gu[0] - c[0] * gu[2], c[0] * gu[1] - c[1] * gu[0]};
  W[3] = mom2[0] + (lx[0] - cx[0]);
  W[4] = mom2[1] + (lx[1] - cx[1]);
  W[5] = 0.0 + (lx[2] - cx[2]);
  /* bias = [m R S(w) S(w) c; S(w) I w] */
  double Sw[9] = {0.0, -w[2], w[1], w[2], 0.0, -w[0], -w[1], w[0], 0.0};
  double RSw[9], RSwSw[9], SwI[9], bias[6];
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 3; j++) {
      double a = 0.0;
      for (int k = 0; k < 3; k++) a += (m * R[3 * i + k]) * Sw[3 * k + j];
      RSw[3 * i + j] = a;
    }
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 3; j++) {
      double a = 0.0;
      for (int k = 0; k < 3; k++) a += RSw[3 * i + k] * Sw[3 * k + j];
      RSwSw[3 * i + j] = a;
    }
  for (int i = 0; i < 3; i++) {
    double a = 0.0;
    for (int k = 0; k < 3; k++) a += RSwSw[3 * i + k] * c[k];
    bias[i] = a;
    for (int j = 0; j < 3; j++) {
      double b = 0.0;
      for (int k = 0; k < 3; k++) b += Sw[3 * i + k] * I[3 * k + j];
      SwI[3 * i + j] = b;
    }
  }
  for (int i = 0; i < 3; i++) {
    double a = 0.0;
    for (int k = 0; k < 3; k++) a += SwI[3 * i + k] * w[k];
    bias[3 + i] = a;
  }
  double *p0 = st + 1, *acc = st + 7, *prevM = st + 13, *r = st + 49;
  if (st[0] == 0.0) {
    st[0] = 1.0;
    memcpy(p0, mom, sizeof mom);
    memcpy(prevM, M, sizeof M);
    return 1;
  }
  for (int i = 0; i < 6; i++) {
    double dm = 0.0;
    for (int k = 0; k < 6; k++) dm += (M[6 * i + k] - prevM[6 * i + k]) * nu[k];
    acc[i] += (W[i] - bias[i] + r[i]) * dt + dm;
  }
  memcpy(prevM, M, sizeof M);
  double rn[6];
  for (int i = 0; i < 6; i++) {
    rn[i] = K[i] * (mom[i] - p0[i] - acc[i]);
    if (!isfinite(rn[i])) return 2;
  }
  memcpy(r, rn, sizeof rn);
  /* _publish: the fluctuation, the slow torque, the tether's filter */
  double *mean = st + 59, *var = st + 65, *slow = st + 71, *tlp = st + 74, *running = st + 76;
  double a = in[46], ks = in[47], kt = in[48];
  const double *hands = in + 49;
  int has_hands = in[52] != 0.0;
  running[0] += dt;
  for (int i = 0; i < 6; i++) {
    mean[i] += a * (rn[i] - mean[i]);
    double d = rn[i] - mean[i];
    var[i] += a * (d * d - var[i]);
  }
  for (int i = 0; i < 3; i++) {
    double rest = has_hands ? rn[3 + i] - hands[i] : rn[3 + i];
    slow[i] += ks * (rest - slow[i]);
  }
  if (tlp[0] == 0.0) {
    tlp[0] = 1.0;
    tlp[1] = tether;
  }
  tlp[1] += kt * (tether - tlp[1]);
  for (int i = 0; i < 6; i++) {
    out[i] = rn[i];
    out[6 + i] = sqrt(var[i] > 0.0 ? var[i] : 0.0);
  }
  for (int i = 0; i < 3; i++) out[12 + i] = slow[i];
  out[15] = tlp[1];
  out[16] = running[0];
  /* WrenchObserver._estimate */
  double mg = m * g;
  int settled = running[0] >= in[58];
  double fmax = fabs(rn[0]), tmax = fabs(rn[3]);
  if (fabs(rn[1]) > fmax) fmax = fabs(rn[1]);
  if (fabs(rn[2]) > fmax) fmax = fabs(rn[2]);
  if (fabs(rn[4]) > tmax) tmax = fabs(rn[4]);
  int bounded = fmax <= in[56] && tmax <= in[57];
  out[17] = slow[1] / mg;
  out[18] = -slow[0] / mg;
  out[19] = 0.0;
  out[20] = tlp[1] + rn[2];
  for (int i = 0; i < 3; i++) {
    out[21 + i] = has_hands ? hands[i] : 0.0;
    out[24 + i] = in[53 + i];
  }
  out[27] = settled && bounded ? 1.0 : 0.0;
  return 0;
}

/* ------------------------------------------------------------------ the base attitude law */

/* BaseController.attitude_rates (eq. DJI_control b) on a mass model's handle. in (47): q_lb (12),
 * R_WB (9, row major), roll, pitch (the measured angles), w_B (3), roll_ref, pitch_ref,
 * com_scale, com_offset (3), mass_scale, mass_kg, g, exact_gravity (0/1), K2 (2), B2 (2), b (2),
 * moment_ff (2), cancel (2: the whole-body mode's torque taken off, else 0), limit.
 * out (18): rates (2), saturated (0/1), ff (3), c (3), I (9); the frames at q_lb written to F
 * (the mass model's, n_frames x 16). */
void sam_attitude(const void *mass, const double *in, double *F, double *out) {
  const double *q = in, *R = in + 12, *w = in + 23;
  double phi = in[21], theta = in[22], roll_ref = in[26], pitch_ref = in[27], com_scale = in[28];
  const double *off = in + 29;
  double mass_scale = in[32], m = in[33], g = in[34];
  int exact = in[35] != 0.0;
  const double *K2 = in + 36, *B2 = in + 38, *b = in + 40, *mff = in + 42;
  const double *cancel = in + 44;
  double lim = in[46];
  double mp[21];
  sam_mass_frames(mass, q, F);
  sam_mass_evaluate(mass, F, mp);
  double c[3], I[9];
  for (int i = 0; i < 3; i++) c[i] = mp[i] * com_scale + off[i];
  for (int k = 0; k < 9; k++) I[k] = mp[3 + k] * mass_scale;
  double e3[3] = {0.0, 0.0, 1.0};
  if (exact) {
    e3[0] = R[6];
    e3[1] = R[7];
    e3[2] = R[8];
  }
  double mg[3] = {m * g * e3[0], m * g * e3[1], m * g * e3[2]};
  double ff[3] = {c[1] * mg[2] - c[2] * mg[1], c[2] * mg[0] - c[0] * mg[2], c[0] * mg[1] - c[1] * mg[0]};
  double err[2] = {phi - roll_ref, theta - pitch_ref};
  double pd[3];
  pd[0] = -B2[0] * w[0] - K2[0] * err[0];
  pd[1] = -B2[1] * w[1] - K2[1] * err[1];
  pd[2] = 0.0;
  double Md[3];
  for (int i = 0; i < 3; i++) {
    double s = 0.0;
    for (int k = 0; k < 3; k++) s += I[3 * i + k] * pd[k];
    Md[i] = ff[i] + s;
  }
  Md[0] += mff[0];
  Md[1] += mff[1];
  Md[0] -= cancel[0];
  Md[1] -= cancel[1];
  double rates[2] = {Md[0] / b[0] + w[0], Md[1] / b[1] + w[1]};
  out[2] = (fabs(rates[0]) > lim || fabs(rates[1]) > lim) ? 1.0 : 0.0;
  for (int i = 0; i < 2; i++) out[i] = rates[i] < -lim ? -lim : (rates[i] > lim ? lim : rates[i]);
  for (int i = 0; i < 3; i++) {
    out[3 + i] = ff[i];
    out[6 + i] = c[i];
  }
  for (int k = 0; k < 9; k++) out[9 + k] = I[k];
}

/* ------------------------------------------------------------------- the joints' health */

typedef struct {
  double lo[12], hi[12], F[5][6];
  double stuck_ticks, stuck_motion, stall_error;
} sam_joints;

static void joints_init(sam_joints *h, const double *d) {
  memcpy(h->lo, d, 12 * sizeof(double));
  memcpy(h->hi, d + 12, 12 * sizeof(double));
  memcpy(h->F, d + 24, 30 * sizeof(double));
  h->stuck_ticks = d[54];
  h->stuck_motion = d[55];
  h->stall_error = d[56];
}

/* doubles: lo (12), hi (12), F (5 x 6), stuck_ticks, stuck_motion, stall_error: 57. */
void *sam_joints_new(const double *d) {
  sam_joints *h = calloc(1, sizeof *h);
  if (h) joints_init(h, d);
  return h;
}

/* HealthMonitor._check_joints' numbers in the usual case (every reading there, last tick's kept):
 * q (12, may be non-finite), qm (14, finite), refs (12, finite). st (60): last q (12), last
 * motor-side joints (12), stuck runs (12), motion while stuck (12), last arm motors (12); updated.
 * out (36): bad (12, 0/1), the motor-side joints (F q_m of each arm, then the neck motors: 12),
 * stalled (12, 0/1). Returns whether any joint is bad. */
static int joints_numbers(const sam_joints *h, const double *q, const double *qm, const double *refs, double *st,
                          double *out) {
  double *last_q = st, *last_ms = st + 12, *runs = st + 24, *motion = st + 36, *last_m = st + 48;
  double *bad = out, *ms = out + 12, *stalled = out + 24;
  for (int s = 0; s < 2; s++)
    for (int j = 0; j < 5; j++) {
      double acc = 0.0;
      for (int k = 0; k < 6; k++) acc += h->F[j][k] * qm[6 * s + k];
      ms[5 * s + j] = acc;
    }
  ms[10] = qm[12];
  ms[11] = qm[13];
  int any = 0;
  for (int i = 0; i < 12; i++) {
    int b = !isfinite(q[i]) || q[i] < h->lo[i] || q[i] > h->hi[i];
    int same = q[i] == last_q[i];
    runs[i] = same ? runs[i] + 1.0 : 0.0;
    motion[i] = same ? motion[i] + fabs(ms[i] - last_ms[i]) : 0.0;
    b = b || (runs[i] >= h->stuck_ticks && motion[i] > h->stuck_motion);
    bad[i] = b ? 1.0 : 0.0;
    any |= b;
    last_q[i] = q[i];
  }
  memcpy(last_ms, ms, 12 * sizeof(double));
  for (int i = 0; i < 12; i++) {
    double moved = fabs(qm[i] - last_m[i]);
    stalled[i] = (fabs(refs[i] - qm[i]) > h->stall_error && moved < 1e-5) ? 1.0 : 0.0;
    last_m[i] = qm[i];
  }
  return any;
}

int sam_joints_check(const void *handle, const double *q, const double *qm, const double *refs, double *st,
                     double *out) {
  return joints_numbers(handle, q, qm, refs, st, out);
}

/* ------------------------------------------------------------------ the health monitor */

typedef struct {
  double c[HC_SIZE];
  sam_joints joints;
} sam_health;

/* doubles: HEALTH_CONSTS (samavatar.control.native) */
void *sam_health_new(const double *d) {
  if (d[HC_N_ROTORS] < 0 || d[HC_N_ROTORS] > H_MAX_ROTORS) return NULL;
  sam_health *h = calloc(1, sizeof *h);
  if (!h) return NULL;
  memcpy(h->c, d, sizeof h->c);
  joints_init(&h->joints, d + HC_JOINTS);
  return h;
}

static int finite_all(const double *x, int n) {
  double s = 0.0;
  for (int i = 0; i < n; i++) s += x[i] * 0.0; /* NaN for a NaN or an infinity, else 0 */
  return s == 0.0;
}

/* a _Run: the condition n ticks in a row */
static int run(double *count, int cond, double n) {
  *count = cond ? *count + 1.0 : 0.0;
  return *count >= n;
}

/* numpy's float remainder (x mod m with the sign of m), as (off + pi) % (2 pi) */
static double py_mod(double x, double m) {
  double r = fmod(x, m);
  if (r != 0.0) {
    if ((m < 0) != (r < 0)) r += m;
  } else {
    r = copysign(0.0, m);
  }
  return r;
}

/* HealthMonitor._check in the usual case: every reading there and valid, no fault active or
 * latched, and none raised this tick. in (HI_*), st (HS_*, the state between ticks), zh (the
 * rigid-rope window's ring, H_ZH_CAP x 4), out (HO_*: the safe state, laid out as HX_*). Returns 0
 * with st, zh and out updated, or 1, with st untouched (zh at most one row past the window), where
 * the reference must decide the tick (a reading
 * missing, invalid or out of range, a fault to raise, a state it alone keeps). The branches
 * follow the reference's, in its order. */
int sam_health_check(const void *handle, const double *in, double *st_io, double *zh, double *out) {
  const sam_health *h = handle;
  const double *c = h->c;
  double st[HS_SIZE];
  memcpy(st, st_io, sizeof st);
  const double t = in[HI_T];
  if (!isfinite(t)) return 1;

  /* motion capture */
  const double *pos = in + HI_P, *quat = in + HI_QUAT, *vel = in + HI_V;
  const double age = in[HI_AGE];
  if (!finite_all(pos, 3) || !finite_all(quat, 4) || !finite_all(vel, 3) || !isfinite(age)) return 1;
  double qn = sqrt(quat[0] * quat[0] + quat[1] * quat[1] + quat[2] * quat[2] + quat[3] * quat[3]);
  if (fabs(qn - 1.0) > 0.05) return 1;
  for (int k = 0; k < 3; k++)
    if (!(c[HC_WS_LO + k] <= pos[k] && pos[k] <= c[HC_WS_HI + k])) return 1;
  if (age < 0.0 || age > c[HC_MOCAP_MAX_AGE]) return 1;
  double *good = st + HS_GOOD;
  if (st[HS_HAVE_GOOD] != 0.0) {
    double dt = t - st[HS_GOOD_T];
    if (dt < 0.0) dt = 0.0;
    double d0 = pos[0] - good[0], d1 = pos[1] - good[1], d2 = pos[2] - good[2];
    double step = sqrt(d0 * d0 + d1 * d1 + d2 * d2);
    const double *gq = good + HX_QUAT_WB;
    double dot = fabs(quat[0] * gq[0] + quat[1] * gq[1] + quat[2] * gq[2] + quat[3] * gq[3]) / qn;
    double turn = 2.0 * acos(dot < 1.0 ? dot : 1.0);
    if (step > c[HC_JUMP_FLOOR] + c[HC_MAX_SPEED] * dt || turn > 0.05 + c[HC_MAX_TURN] * dt) return 1;
  }
  double *safe = out + HO_SAFE;
  double *s_p = safe + HX_P_W, *s_v = safe + HX_V_W, *s_q = safe + HX_QUAT_WB, *s_e = safe + HX_EULER_RAD;
  double *s_w = safe + HX_W_B, *s_j = safe + HX_Q_LB, *s_dq = safe + HX_DQ_LB, *s_m = safe + HX_Q_MOTORS_RAD;
  double *s_c = safe + HX_HAND_CLOSURE;
  for (int k = 0; k < 3; k++) s_p[k] = pos[k], s_v[k] = vel[k];
  for (int k = 0; k < 4; k++) s_q[k] = quat[k] / qn;
  {
    double w = s_q[0], x = s_q[1], y = s_q[2], z = s_q[3];
    double sp = 2.0 * (w * y - z * x);
    s_e[0] = atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y));
    s_e[1] = asin(sp < -1.0 ? -1.0 : (sp > 1.0 ? 1.0 : sp));
    s_e[2] = atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z));
  }

  /* gyro */
  const double *w = in + HI_W;
  if (!finite_all(w, 3)) return 1;
  {
    double m = fabs(w[0]);
    if (fabs(w[1]) > m) m = fabs(w[1]);
    if (fabs(w[2]) > m) m = fabs(w[2]);
    if (m > c[HC_GYRO_MAX]) return 1;
  }
  double *lw = st + HS_LAST_W;
  int same = st[HS_HAVE_LAST_W] != 0.0 && w[0] == lw[0] && w[1] == lw[1] && w[2] == lw[2];
  for (int k = 0; k < 3; k++) lw[k] = w[k];
  st[HS_HAVE_LAST_W] = 1.0;
  if (run(st + HS_GYRO_RUN, same, c[HC_GYRO_TICKS])) return 1;
  for (int k = 0; k < 3; k++) s_w[k] = w[k];

  /* joints and motors (the reference's native path: every reading there, last tick's kept) */
  const double *q = in + HI_Q, *dq = in + HI_DQ, *qm = in + HI_QM, *refs = in + HI_REFS;
  if (st[HS_HAVE_JOINTS] == 0.0 || !finite_all(dq, 12) || !finite_all(qm, 14) || !finite_all(refs, 12)) return 1;
  double jout[36];
  if (joints_numbers(&h->joints, q, qm, refs, st + HS_JOINTS, jout)) return 1;
  for (int side = 0; side < 2; side++) {
    int stuck = 0;
    for (int k = 0; k < 6; k++) stuck |= jout[24 + 6 * side + k] != 0.0;
    if (run(st + HS_STALL_RUN + side, stuck, c[HC_STALL_TICKS])) return 1;
  }
  for (int k = 0; k < 12; k++) s_j[k] = q[k], s_dq[k] = dq[k];
  for (int k = 0; k < 14; k++) s_m[k] = qm[k];

  /* hands */
  const double *cl = in + HI_CLOSURE, *cmd = in + HI_CMD_C;
  if (!finite_all(cl, 2)) return 1;
  int have_cmd = in[HI_HAVE_CMD] != 0.0 && finite_all(cmd, 2);
  double *last_cl = st + HS_LAST_CLOSURE;
  for (int side = 0; side < 2; side++) {
    if (!(-0.05 <= cl[side] && cl[side] <= 1.05)) return 1;
    int moving = st[HS_HAVE_LAST_CLOSURE] != 0.0 && fabs(cl[side] - last_cl[side]) > 1e-6;
    int off = have_cmd && fabs(cmd[side] - cl[side]) > c[HC_HAND_ERROR];
    if (run(st + HS_HAND_RUN + side, off && !moving, c[HC_HAND_TICKS]) && have_cmd) return 1;
  }
  for (int side = 0; side < 2; side++) {
    double x = cl[side];
    s_c[side] = x < 0.0 ? 0.0 : (x > 1.0 ? 1.0 : x);
    last_cl[side] = x;
  }
  st[HS_HAVE_LAST_CLOSURE] = 1.0;

  /* rotors (ESC telemetry): skipped, as the reference does, where either reading is missing */
  const int n = (int)c[HC_N_ROTORS];
  const double *sp = in + HI_SPEED, *rc = in + HI_RCMD;
  if (in[HI_HAVE_ROTORS] != 0.0 && finite_all(sp, n) && finite_all(rc, n)) {
    double cm[H_MAX_ROTORS], *lag = st + HS_LAG;
    for (int k = 0; k < n; k++) {
      double x = 0.0 > rc[k] ? 0.0 : rc[k]; /* Python's min(max(c, 0.0), 1.0), zeros' signs too */
      cm[k] = 1.0 < x ? 1.0 : x;
    }
    if (st[HS_HAVE_LAG] == 0.0) {
      for (int k = 0; k < n; k++) lag[k] = cm[k];
    } else if (t > st[HS_ROTOR_T]) {
      double gap = t - st[HS_ROTOR_T];
      double a = 1.0 - exp(-(1.0 < gap ? 1.0 : gap) / c[HC_ROTOR_TAU]);
      for (int k = 0; k < n; k++) lag[k] = lag[k] + a * (cm[k] - lag[k]);
    }
    st[HS_HAVE_LAG] = 1.0;
    st[HS_ROTOR_T] = t;
    double floor_ = sqrt(c[HC_ROTOR_MIN_MEDIAN]);
    int any_out = 0, any_weak = 0, any_stuck = 0;
    for (int k = 0; k < n; k++) {
      double e = sqrt(lag[k]);
      int loaded = e > floor_;
      double ratio = loaded ? sp[k] / (1e-9 > e ? 1e-9 : e) : 1.0;
      int o = loaded && ratio < c[HC_ROTOR_OUT_RATIO];
      any_out |= o;
      any_weak |= loaded && ratio < 0.8 && !o;
      any_stuck |= sp[k] > c[HC_ROTOR_STUCK_SPEED] && sp[k] > e + c[HC_ROTOR_STUCK_MARGIN];
    }
    if (run(st + HS_OUT_RUN, any_out, c[HC_ROTOR_TICKS])) return 1;
    if (run(st + HS_WEAK_RUN, any_weak, 2.0 * c[HC_ROTOR_TICKS])) return 1;
    if (run(st + HS_STUCK_RUN, any_stuck, c[HC_ROTOR_TICKS])) return 1;
  }

  /* tether load cell */
  const double f_t = in[HI_F_T];
  double tether_n = 0.0;
  out[HO_TENSION] = f_t;
  if (f_t > 0.0) {
    double x = in[HI_TENSION];
    if (!isfinite(x) || x < -1.0) return 1;
    tether_n = x;
    out[HO_TENSION] = x;
    if (run(st + HS_SLACK_RUN, x < c[HC_SLACK_FRACTION] * f_t, c[HC_TETHER_TICKS])) return 1;
    if (run(st + HS_OVERLOAD_RUN, x > f_t + c[HC_OVERLOAD_N], c[HC_TETHER_TICKS])) return 1;
  }

  /* a rigid rope (the window of the last rigid_window s, a ring in zh) */
  if (in[HI_HAVE_Z_REF] != 0.0 && f_t > 0.0) {
    const double z_ref = in[HI_Z_REF], z = s_p[2];
    if (!isfinite(z_ref)) return 1;
    int head = (int)st[HS_ZH_HEAD], cnt = (int)st[HS_ZH_N];
    if (cnt >= H_ZH_CAP) return 1;
    double *e = zh + 4 * ((head + cnt) % H_ZH_CAP);
    e[0] = t, e[1] = z_ref, e[2] = z, e[3] = tether_n;
    cnt++;
    while (cnt > 0 && zh[4 * head] < t - c[HC_RIGID_WINDOW]) head = (head + 1) % H_ZH_CAP, cnt--;
    st[HS_ZH_HEAD] = head, st[HS_ZH_N] = cnt;
    const double *first = zh + 4 * head;
    double t0 = first[0], ref0 = first[1], z0 = first[2], f0 = first[3];
    double d_ref = z_ref - ref0, d_f = tether_n - f0;
    double since = t - c[HC_RIGID_RECENT_S];
    int rigid = t - t0 >= 0.9 * c[HC_RIGID_WINDOW] && fabs(d_ref) > c[HC_RIGID_REF] &&
                fabs(z - z0) < c[HC_RIGID_MOTION];
    if (rigid) {
      double z_since = z;
      for (int i = 0; i < cnt; i++) {
        const double *r = zh + 4 * ((head + i) % H_ZH_CAP);
        if (r[0] >= since) {
          z_since = r[2];
          break;
        }
      }
      rigid = fabs(z - z_since) < c[HC_RIGID_RECENT_M] && d_f * d_ref < 0.0 && fabs(d_f) > c[HC_RIGID_FORCE];
    }
    if (rigid) {
      double sgn = d_ref > 0.0 ? 1.0 : (d_ref < 0.0 ? -1.0 : 0.0);
      int mono = 1;
      for (int i = 0; i + 1 < cnt; i++) {
        double a = zh[4 * ((head + i) % H_ZH_CAP) + 1], b = zh[4 * ((head + i + 1) % H_ZH_CAP) + 1];
        mono &= (b - a) * sgn >= -1e-9;
      }
      double half = zh[4 * ((head + cnt / 2) % H_ZH_CAP) + 1] - ref0;
      rigid = mono && fabs(half) > 0.35 * fabs(d_ref) && fabs(d_ref - half) > 0.35 * fabs(d_ref);
    }
    if (rigid) return 1;
  } else {
    st[HS_ZH_HEAD] = 0.0, st[HS_ZH_N] = 0.0;
  }

  /* AHRS against motion capture */
  const double *ahrs = in + HI_AHRS;
  if (in[HI_HAVE_AHRS] != 0.0 && finite_all(ahrs, 3)) {
    const double pi = 3.141592653589793; /* math.pi */
    double o0 = py_mod(ahrs[0] - s_e[0] + pi, 2.0 * pi) - pi;
    double o1 = py_mod(ahrs[1] - s_e[1] + pi, 2.0 * pi) - pi;
    double m = fabs(o0) > fabs(o1) ? fabs(o0) : fabs(o1);
    if (run(st + HS_AHRS_RUN, m > c[HC_AHRS_MAX], c[HC_AHRS_TICKS])) return 1;
    if (st[HS_AHRS_RUN] == 0.0) st[HS_AHRS_OFFSET] = 0.0, st[HS_AHRS_OFFSET + 1] = 0.0;
  }

  /* a good pose: it becomes the last good state */
  st[HS_HAVE_GOOD] = 1.0;
  st[HS_GOOD_T] = t;
  memcpy(good, safe, HX_SIZE * sizeof(double));
  st[HS_GOOD_TENSION] = out[HO_TENSION];
  out[HO_AGE] = age;
  out[HO_TETHER_N] = tether_n;
  memcpy(st_io, st, sizeof st);
  return 0;
}

/* ------------------------------------------------------------ the whole stack's usual tick */

static double clampd(double x, double lo, double hi) { return x < lo ? lo : (x > hi ? hi : x); }

/* geometry.rotation_from_quat (normalised first); 1 for a zero quaternion */
static int rot_from_quat(const double *q, double *R) {
  double w = q[0], x = q[1], y = q[2], z = q[3];
  double n = sqrt(w * w + x * x + y * y + z * z);
  if (n < 1e-12) return 1;
  w = w / n, x = x / n, y = y / n, z = z / n;
  R[0] = 1 - 2 * (y * y + z * z), R[1] = 2 * (x * y - w * z), R[2] = 2 * (x * z + w * y);
  R[3] = 2 * (x * y + w * z), R[4] = 1 - 2 * (x * x + z * z), R[5] = 2 * (y * z - w * x);
  R[6] = 2 * (x * z - w * y), R[7] = 2 * (y * z + w * x), R[8] = 1 - 2 * (x * x + y * y);
  return 0;
}

static void mat3_mul(const double *A, const double *B, double *C) {
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 3; j++) C[3 * i + j] = A[3 * i] * B[j] + A[3 * i + 1] * B[3 + j] + A[3 * i + 2] * B[6 + j];
}

/* OnboardStack.tick's usual tick, in one call (stack.py is the reference
 * and says what each step is): the health monitor's usual tick, then, for a fresh intent in
 * flight with no fault, the planner, the base law (altitude, yaw, attitude), both arms (joint
 * targets, or the CLIK toward the palm targets), the neck, the hands, the command's guard, and
 * the observation (the hands' forces every hand_every-th tick, the wrench observer on the command
 * the autopilot flies now). p: the pointer table (TP_*); its consts (TC_*), in (TI_*) and out
 * (TO_*). C keeps no state of the stack's own: it comes in and goes out each tick; the parts'
 * states (the health monitor's, the hands' filter, the observer's) are theirs as on their own.
 * Returns 1: the health monitor's reference must run the tick (nothing changed); 2: the health
 * tick ran (its out and state), the rest must run in the reference (a rare solve, a value that
 * is not finite: nothing else changed); 3: the command is in out, its observation must run in the
 * reference (nothing of it changed); 0: all of it in out. */
int sam_stack_tick(void **p) {
  const double *c = p[TP_CONSTS], *in = p[TP_IN];
  double *out = p[TP_OUT];
  if (sam_health_check(p[TP_HEALTH], p[TP_HEALTH_IN], p[TP_HEALTH_ST], p[TP_HEALTH_ZH], p[TP_HEALTH_OUT])) return 1;
  const double *hin = p[TP_HEALTH_IN], *ho = p[TP_HEALTH_OUT];
  const double *safe = ho + HO_SAFE;
  const double *sp = safe + HX_P_W, *sv = safe + HX_V_W, *se = safe + HX_EULER_RAD, *sw = safe + HX_W_B;
  const double *sj = safe + HX_Q_LB, *sm = safe + HX_Q_MOTORS_RAD, *sc = safe + HX_HAND_CLOSURE;
  const double two_pi = 2.0 * 3.14159265358979323846;
  double dt = c[TC_DT], R[9];
  if (rot_from_quat(safe + HX_QUAT_WB, R) || in[TI_HAND_BACK] == 2.0) return 2;

  /* the planner (Planner.update) */
  double climb = isfinite(in[TI_CLIMB]) ? in[TI_CLIMB] : 0.0;
  climb = clampd(climb, -c[TC_MAX_CLIMB], c[TC_MAX_CLIMB]);
  double z0 = in[TI_Z0], band = c[TC_BAND];
  double z = clampd(in[TI_Z_REF] + climb * dt, z0 - band, z0 + band);
  double yr = isfinite(in[TI_YAW_RATE]) ? in[TI_YAW_RATE] : 0.0;
  yr = clampd(yr, -c[TC_MAX_YAW_RATE], c[TC_MAX_YAW_RATE]);
  double psi = remainder(in[TI_PSI_REF] + yr * dt, two_pi);
  double hands[6], clamped[2] = {0.0, 0.0};
  memcpy(hands, in + TI_HANDS_REF, sizeof hands);
  int targets_ok = in[TI_HAS_TARGETS] != 0.0 && finite_all(in + TI_TARGETS, 6);
  if (targets_ok) {
    double step = c[TC_MAX_HAND_SPEED] * dt, reach = c[TC_REACH];
    for (int s = 0; s < 2; s++) {
      const double *tg = in + TI_TARGETS + 3 * s, *sh = c + TC_SHOULDERS + 3 * s;
      double d[3] = {tg[0] - sh[0], tg[1] - sh[1], tg[2] - sh[2]};
      double n = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
      if (n > reach)
        for (int i = 0; i < 3; i++) d[i] *= reach / n;
      double goal[3], off[3], e[3];
      for (int i = 0; i < 3; i++) {
        goal[i] = sh[i] + d[i];
        off[i] = goal[i] - tg[i];
        e[i] = goal[i] - hands[3 * s + i];
      }
      clamped[s] = sqrt(off[0] * off[0] + off[1] * off[1] + off[2] * off[2]) > 1e-6 ? 1.0 : 0.0;
      double m = sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2]);
      for (int i = 0; i < 3; i++) hands[3 * s + i] = m <= step ? goal[i] : hands[3 * s + i] + e[i] * (step / m);
    }
  }
  double head[2] = {in[TI_HEAD_REF], in[TI_HEAD_REF + 1]};
  if (in[TI_HAS_HEAD] != 0.0 && finite_all(in + TI_HEAD, 2)) {
    double step = c[TC_MAX_HEAD_RATE] * dt;
    for (int i = 0; i < 2; i++) head[i] += clampd(in[TI_HEAD + i] - head[i], -step, step);
  }
  int joints_ok = in[TI_HAS_JOINTS] != 0.0 && finite_all(in + TI_JOINTS, 10);
  int orient_ok = in[TI_HAS_ORIENT] != 0.0 && finite_all(in + TI_ORIENT, 18);

  /* the base law (OnboardStack._base_command, BaseController.__call__); in whole-body mode the
   * caller's f_t holds the observer's lift and cancel its torque */
  int mode = (int)c[TC_MODE];
  double m = c[TC_MASS], g = c[TC_G];
  double thrust = m * g - in[TI_F_T] + m * (-c[TC_B1] * sv[2] - c[TC_K1] * (sp[2] - z));
  double raw = thrust / c[TC_MAX_THRUST];
  double frac = clampd(raw, 0.0, 1.0);
  int saturated = !(0.0 <= raw && raw <= 1.0);
  double yaw = -c[TC_K_YAW] * remainder(se[2] - psi, two_pi) + yr;
  double *ai = p[TP_ATT_IN], *ao = p[TP_ATT_OUT];
  double ap[4] = {frac, 0.0, 0.0, yaw}; /* dji: zero roll and pitch angles (the AHRS offset is zero) */
  if (mode != 0) {
    memcpy(ai, sj, 12 * sizeof(double));
    memcpy(ai + 12, R, sizeof R);
    ai[21] = se[0], ai[22] = se[1];
    memcpy(ai + 23, sw, 3 * sizeof(double));
    ai[26] = ai[27] = 0.0; /* roll and pitch references */
    ai[42] = ai[43] = 0.0; /* no stuck rotor's moment */
    ai[44] = in[TI_CANCEL], ai[45] = in[TI_CANCEL + 1];
    sam_attitude(p[TP_MASS], ai, p[TP_FRAMES], ao);
    if (ao[2] != 0.0) saturated = 1;
    ap[1] = ao[0], ap[2] = ao[1];
  }
  double hover_bias = in[TI_HOVER_BIAS], hold = in[TI_HOLD_THRUST];
  if (hin[HI_F_T] > 0.0 && isfinite(frac)) { /* the rope is there: learn the hover thrust */
    hover_bias += 0.005 * (frac - in[TI_HOVER] - hover_bias);
    hold = clampd(in[TI_HOVER] + hover_bias, 0.0, 1.0);
  }

  /* the arms (OnboardStack._drive_arms, ArmClik.reset and step) */
  double qa[10], diag[6] = {0}, motors[12];
  memcpy(qa, in + TI_Q_ARMS, sizeof qa);
  const double *lo = c + TC_ARM_LO, *hi = c + TC_ARM_HI;
  if (joints_ok) {
    for (int s = 0; s < 2; s++)
      for (int j = 0; j < 5; j++) qa[5 * s + j] = clampd(in[TI_JOINTS + 5 * s + j], lo[j], hi[j]);
  } else {
    int pose = c[TC_POSE] != 0.0;
    for (int s = 0; s < 2; s++) {
      const double *Ri = c + TC_MOUNTS_INV + 12 * s, *pi = Ri + 9, *hb = hands + 3 * s;
      double xd[3], Rd[9] = {0}, dq[5];
      for (int i = 0; i < 3; i++) xd[i] = Ri[3 * i] * hb[0] + Ri[3 * i + 1] * hb[1] + Ri[3 * i + 2] * hb[2] + pi[i];
      if (pose) {
        double RB[9];
        if (orient_ok) {
          memcpy(RB, in + TI_ORIENT + 9 * s, sizeof RB);
        } else { /* the palm's orientation now: OnboardStack.palm_orientation_B */
          double T[16], Rp[9];
          sam_clik_pose(p[TP_CLIK_LEFT + s], qa + 5 * s, T);
          for (int i = 0; i < 3; i++)
            for (int j = 0; j < 3; j++) Rp[3 * i + j] = T[4 * i + j];
          mat3_mul(c + TC_MOUNTS_R + 9 * s, Rp, RB);
        }
        mat3_mul(Ri, RB, Rd);
      }
      if (!finite_all(xd, 3) || (pose && !finite_all(Rd, 9))) return 2;
      if (sam_clik_velocity(p[TP_CLIK_LEFT + s], qa + 5 * s, xd, Rd, pose, dq, diag + 3 * s)) return 2;
      for (int j = 0; j < 5; j++) qa[5 * s + j] = clampd(qa[5 * s + j] + dq[j] * dt, lo[j], hi[j]);
    }
  }
  const double *Fp = c + TC_F_PINV;
  for (int s = 0; s < 2; s++)
    for (int i = 0; i < 6; i++) {
      double a = 0.0;
      for (int j = 0; j < 5; j++) a += Fp[5 * i + j] * qa[5 * s + j];
      motors[6 * s + i] = a;
    }

  /* the neck (HeadIK.joints) and the hands (HandCommand.step) */
  double head_q[2] = {clampd(-head[0], c[TC_HEAD_LO], c[TC_HEAD_HI]),
                      clampd(head[1] - c[TC_TILT_OFFSET], c[TC_HEAD_LO + 1], c[TC_HEAD_HI + 1])};
  double hc[2] = {in[TI_HAND_CMD], in[TI_HAND_CMD + 1]};
  if (in[TI_HAS_CLOSURE] != 0.0) {
    double step = c[TC_HAND_RATE] * dt;
    for (int i = 0; i < 2; i++) {
      double tgt = in[TI_CLOSURE + i];
      if (isfinite(tgt)) hc[i] += clampd(clampd(tgt, 0.0, 1.0) - hc[i], -step, step);
    }
  }

  /* the guard (OnboardStack._guard): anything not finite goes to the reference, which says so */
  if (!finite_all(ap, 4) || !finite_all(motors, 12) || !finite_all(head_q, 2) || !finite_all(hc, 2)) return 2;
  double lim = mode == 0 ? c[TC_TILT_LIM] : c[TC_RATE_LIM];
  ap[0] = clampd(ap[0], 0.0, 1.0);
  ap[1] = clampd(ap[1], -lim, lim);
  ap[2] = clampd(ap[2], -lim, lim);
  ap[3] = clampd(ap[3], -c[TC_YAW_LIM], c[TC_YAW_LIM]);
  for (int i = 0; i < 2; i++) head_q[i] = clampd(head_q[i], c[TC_HEAD_LO + i], c[TC_HEAD_HI + i]);

  out[TO_Z] = z, out[TO_PSI] = psi, out[TO_YAW_RATE] = yr;
  memcpy(out + TO_HANDS, hands, sizeof hands);
  out[TO_TARGETS_OK] = targets_ok;
  out[TO_CLAMPED] = clamped[0], out[TO_CLAMPED + 1] = clamped[1];
  out[TO_HEAD] = head[0], out[TO_HEAD + 1] = head[1];
  out[TO_JOINTS_OK] = joints_ok, out[TO_ORIENT_OK] = orient_ok;
  memcpy(out + TO_AP, ap, sizeof ap);
  out[TO_SATURATED] = saturated;
  memcpy(out + TO_Q_ARMS, qa, sizeof qa);
  out[TO_CLIK] = !joints_ok;
  memcpy(out + TO_DIAG, diag, sizeof diag);
  memcpy(out + TO_MOTORS, motors, sizeof motors);
  memcpy(out + TO_HEAD_Q, head_q, sizeof head_q);
  out[TO_HAND_CMD] = hc[0], out[TO_HAND_CMD + 1] = hc[1];
  for (int i = 0; i < 2; i++) out[TO_CLOSURE + i] = clampd(hc[i], 0.0, 1.0);
  out[TO_HOVER_BIAS] = hover_bias, out[TO_HOLD_THRUST] = hold;
  if (mode != 0) memcpy(out + TO_FF, ao + 3, 15 * sizeof(double)); /* ff, c, I: TO_FF, TO_COM, TO_INERTIA */

  /* the observation (OnboardStack._observe): the hands' forces, the observer (not in angle
   * mode: the base law has no inertia then, and the observer needs the rate loop's moment) */
  int any_inertia = 0;
  for (int k = 0; k < 9 && mode != 0; k++) any_inertia |= ao[9 + k] != 0.0;
  if ((mode != 0 && !any_inertia) || !isfinite(ho[HO_TETHER_N]) || in[TI_HAND_BACK] == 3.0) return 3;
  if (mode == 0) sam_mass_frames(p[TP_MASS], sj, p[TP_FRAMES]); /* the hands' (no attitude law ran) */
  double ticks = in[TI_HAND_TICKS] + 1.0;
  int read = ticks >= c[TC_HAND_EVERY];
  const double *torque = in + TI_HAND_TORQUE, *force = in + TI_HAND_FORCE;
  if (read) {
    double *hi_ = p[TP_HANDS_IN], *hout = p[TP_HANDS_OUT];
    memcpy(hi_, R, sizeof R);
    memcpy(hi_ + 9, sj, 12 * sizeof(double));
    memcpy(hi_ + 21, sm, 12 * sizeof(double));
    hi_[33] = sc[0], hi_[34] = sc[1];
    hi_[35] = hi_[36] = hi_[37] = 1.0; /* the closure is there, both arms ok */
    if (sam_hands_update(p[TP_HANDS], p[TP_FRAMES], hi_, p[TP_HANDS_ST], hout)) return 3;
    ticks = 0.0;
    torque = hout + 22, force = hout + 25;
  }
  double code = mode == 0 ? -2.0 : -1.0;
  if (mode != 0 && in[TI_HAS_FLOWN] != 0.0) {
    double *oi = p[TP_OBS_IN];
    memcpy(oi, R, sizeof R);
    memcpy(oi + 9, sv, 3 * sizeof(double));
    memcpy(oi + 12, sw, 3 * sizeof(double));
    oi[15] = m;
    memcpy(oi + 16, ao + 6, 12 * sizeof(double)); /* c (3), I (9) */
    oi[28] = ho[HO_TETHER_N];
    memcpy(oi + 29, in + TI_FLOWN, 3 * sizeof(double));
    memcpy(oi + 49, torque, 3 * sizeof(double));
    oi[52] = 1.0;
    memcpy(oi + 53, force, 3 * sizeof(double));
    code = sam_observer_step(oi, p[TP_OBS_ST], p[TP_OBS_OUT]);
  }
  out[TO_HAND_TICKS] = ticks;
  out[TO_HANDS_READ] = read;
  out[TO_OBS_CODE] = code;
  return 0;
}
