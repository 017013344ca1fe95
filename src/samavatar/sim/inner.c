/* The simulator's inner loops inside the physics step: MuJoCo's mjcb_control.
 *
 * The same maths, rates and order as the Python reference in samavatar/sim/simulator.py
 * (Simulator.advance, _bus_tick, _autopilot_tick, _world_tick, _sample_mocap_between) and
 * samavatar/sim/autopilot.py (DJIAutopilot.update, mix_wrench); see samavatar/sim/native.py.
 *
 * MuJoCo calls the callback in each step's mj_forward after the position and velocity stages
 * (and their sensors), before actuation. The reference runs its ticks between mj_step calls,
 * reading what the last step's forward pass computed (xmat, the gyro, the sites at the
 * previous step's time): so each call keeps those for the next, and a tick reads the kept ones.
 * The actuator forces are still the previous step's when the callback runs.
 *
 * Random numbers come from the simulator's numpy generators (bitgen_t) through numpy's own
 * distributions (libnpyrandom), in the reference's order: the two draw the same numbers.
 */
#include <math.h>
#include <stddef.h>
#include <string.h>

#include <mujoco/mujoco.h>

#include "numpy/random/bitgen.h"
#include "sam_inner.h"

double random_standard_normal(bitgen_t *bitgen_state);

static _Thread_local sam_inner *armed = NULL;

int sam_sizeof(void) { return (int)sizeof(sam_inner); }

static double gauss(void *g) { return random_standard_normal((bitgen_t *)g); }

static double uniform(void *g) {
  bitgen_t *b = (bitgen_t *)g;
  return b->next_double(b->state);
}

static double clampd(double x, double lo, double hi) { return x < lo ? lo : (x > hi ? hi : x); }

/* out = A B, 3 x 3 row-major */
static void mat3_mul(const double A[9], const double B[9], double out[9]) {
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 3; j++) out[3 * i + j] = A[3 * i] * B[j] + A[3 * i + 1] * B[3 + j] + A[3 * i + 2] * B[6 + j];
}

/* Rx(roll) Ry(pitch): an attitude estimate's error (simulator._small_rotation) */
static void small_rotation(double roll, double pitch, double E[9]) {
  double cr = cos(roll), sr = sin(roll), cp = cos(pitch), sp = sin(pitch);
  double rx[9] = {1.0, 0.0, 0.0, 0.0, cr, -sr, 0.0, sr, cr};
  double ry[9] = {cp, 0.0, sp, 0.0, 1.0, 0.0, -sp, 0.0, cp};
  mat3_mul(rx, ry, E);
}

/* whether a clock ticks at step k: a time j P in ((k - 1) dt, k dt] (core.StepClock.ticks) */
static int clock_ticks(long k, int every, long period_ns, long dt_ns) {
  if (every) return k % every == 0;
  return k == 0 || (k * dt_ns) / period_ns != ((k - 1) * dt_ns) / period_ns;
}

/* ------------------------------------------------------------------ motor bus */

static void apply_servos(sam_inner *s, mjData *d) {
  const double *q = (const double *)s->servo_q;
  const double *closure = (const double *)s->hand_closure;
  for (int side = 0; side < 2; side++) {
    for (int i = 0; i < 5; i++) {
      double acc = 0.0;
      for (int j = 0; j < 6; j++) acc += s->F[6 * i + j] * q[6 * side + j];
      d->ctrl[s->arm_act[5 * side + i]] = acc;
    }
  }
  d->ctrl[s->head_act[0]] = q[12];
  d->ctrl[s->head_act[1]] = q[13];
  d->ctrl[s->hand_act[0]] = closure[0] * s->synergy_closed;
  d->ctrl[s->hand_act[1]] = closure[1] * s->synergy_closed;
}

static void bus_tick(sam_inner *s, mjData *d) {
  double *q = (double *)s->servo_q, *ref = (double *)s->servo_ref;
  for (int i = 0; i < 14; i++) {
    double dq = (ref[i] - q[i]) * s->alpha[i];
    if (dq > s->max_step[i]) dq = s->max_step[i];
    if (dq < -s->max_step[i]) dq = -s->max_step[i];
    q[i] += dq;
  }
  double *c = (double *)s->hand_closure;
  const double *t = (const double *)s->hand_target;
  if (c[0] != t[0] || c[1] != t[1]) {
    for (int i = 0; i < 2; i++) c[i] += clampd(t[i] - c[i], -s->hand_step, s->hand_step);
  }
  apply_servos(s, d);
}

/* -------------------------------------------------------------- the autopilot */

/* rotor thrusts for the wrench w = [T, Mx, My, Mz]; yaw gives way first (DJIAutopilot.mix_wrench) */
static void mix_wrench(sam_inner *s, const double w_in[4], double *f) {
  int n = s->nrot;
  double lo = INFINITY, hi = -INFINITY;
  for (int k = 0; k < n; k++) {
    const double *a = s->A_pinv + 4 * k;
    f[k] = a[0] * w_in[0] + a[1] * w_in[1] + a[2] * w_in[2] + a[3] * w_in[3];
    if (f[k] < lo) lo = f[k];
    if (f[k] > hi) hi = f[k];
  }
  if (lo >= 0.0 && hi <= s->rotor_max) {
    s->thrust_n = w_in[0];
    s->saturated = 0;
    return;
  }
  double w[4] = {w_in[0], w_in[1], w_in[2], w_in[3]};
  double yaw = w_in[3], a = 0.0, b = 1.0;
  for (int it = 0; it < 12; it++) {
    double mid = 0.5 * (a + b);
    w[3] = yaw * mid;
    double glo = INFINITY, ghi = -INFINITY;
    for (int k = 0; k < n; k++) {
      const double *r = s->A_pinv + 4 * k;
      double g = r[0] * w[0] + r[1] * w[1] + r[2] * w[2] + r[3] * w[3];
      if (g < glo) glo = g;
      if (g > ghi) ghi = g;
    }
    if (glo >= 0.0 && ghi <= s->rotor_max)
      a = mid;
    else
      b = mid;
  }
  w[3] = yaw * a;
  for (int k = 0; k < n; k++) {
    const double *r = s->A_pinv + 4 * k;
    f[k] = clampd(r[0] * w[0] + r[1] * w[1] + r[2] * w[2] + r[3] * w[3], 0.0, s->rotor_max);
  }
  s->saturated = 1;
  s->saturation_count += 1;
}

/* one inner-loop tick: attitude R (row-major), body rates w -> rotor thrusts f (DJIAutopilot.update) */
static void autopilot_update(sam_inner *s, const double R[9], const double w[3], double *f) {
  const double *c = s->cmd;
  double *integ = (double *)s->integral, *mom = (double *)s->moment;
  if (c[5] != 0.0) { /* motors off */
    s->thrust_n = 0.0;
    s->saturated = 0;
    for (int i = 0; i < 3; i++) integ[i] = mom[i] = 0.0;
    for (int k = 0; k < s->nrot; k++) f[k] = 0.0;
    return;
  }
  double rx, ry;
  if (c[4] == 0.0) { /* angle mode */
    double phi = atan2(R[7], R[8]);
    double theta = asin(clampd(-R[6], -1.0, 1.0));
    double lim = s->max_angle_rate;
    rx = clampd(s->angle_gain * (c[1] - phi), -lim, lim);
    ry = clampd(s->angle_gain * (c[2] - theta), -lim, lim);
  } else {
    rx = c[1];
    ry = c[2];
  }
  const double *b = s->rate_gain;
  double e[3] = {rx - w[0], ry - w[1], c[3] - w[2]};
  if (s->ki > 0.0) {
    for (int i = 0; i < 3; i++) {
      double lim_i = s->integral_limit / (b[i] * s->ki);
      integ[i] = clampd(integ[i] + e[i] * s->dt_ap, -lim_i, lim_i);
    }
    for (int i = 0; i < 3; i++) e[i] = e[i] + s->ki * integ[i];
  }
  double m[3] = {b[0] * e[0], b[1] * e[1], b[2] * e[2]};
  if (s->moment_alpha < 1.0) {
    for (int i = 0; i < 3; i++) {
      mom[i] += s->moment_alpha * (m[i] - mom[i]);
      m[i] = mom[i];
    }
  }
  double wrench[4] = {c[0] * s->max_thrust, m[0], m[1], m[2]};
  mix_wrench(s, wrench, f);
}

/* ------------------------------------------------------- the world's weather */

static void world_tick(sam_inner *s, const mjData *d, const double R[9]) {
  double *turb = (double *)s->turb, *ext = (double *)s->ext_base;
  if (s->turb_on) {
    double a = s->turb_decay, k = sqrt(1.0 - a * a);
    double z[6];
    for (int i = 0; i < 6; i++) z[i] = gauss(s->rng_world);
    for (int i = 0; i < 6; i++) turb[i] = a * turb[i] + s->turb_sd[i] * k * z[i];
    for (int i = 0; i < 3; i++) ext[i] = turb[i];
    for (int i = 0; i < 3; i++) ext[3 + i] = R[3 * i] * turb[3] + R[3 * i + 1] * turb[4] + R[3 * i + 2] * turb[5];
  }
  if (s->drift_on) {
    double *ahrs = (double *)s->ahrs_world;
    double z0 = gauss(s->rng_world), z1 = gauss(s->rng_world);
    ahrs[0] += s->drift_step * z0;
    ahrs[1] += s->drift_step * z1;
  }
  if (s->downwash_on) {
    double *hands = (double *)s->ext_hands;
    for (int h = 0; h < 2; h++) {
      double rel[3], pB[3];
      for (int i = 0; i < 3; i++) rel[i] = s->prev_palm[3 * h + i] - s->prev_base[i];
      for (int j = 0; j < 3; j++) pB[j] = rel[0] * R[j] + rel[1] * R[3 + j] + rel[2] * R[6 + j];
      double sum = 0.0;
      for (int k = 0; k < s->nrot; k++) {
        double dx = s->rotor_xy[2 * k] - pB[0], dy = s->rotor_xy[2 * k + 1] - pB[1];
        double thrust = d->actuator_force[s->rotor_act[k]];
        if (thrust < 0.0) thrust = 0.0;
        if (dx * dx + dy * dy < s->prop_r2 && pB[2] < 0.0) sum += thrust;
      }
      double f = sum * s->downwash_gain;
      for (int i = 0; i < 3; i++) hands[3 * h + i] = f * -R[3 * i + 2];
    }
  }
}

static void autopilot_tick(sam_inner *s, mjData *d) {
  /* an SDK release due at this tick (worked out in Python) */
  while (s->switch_i < s->n_switch && s->switch_tick[s->switch_i] == s->ap_i) {
    memcpy(s->cmd, s->switch_cmd + 6 * s->switch_i, 6 * sizeof(double));
    s->switch_i++;
  }
  s->ap_i++;
  double R[9], w[3];
  memcpy(R, s->prev_R, sizeof R);
  memcpy(w, s->prev_gyro, sizeof w);
  if (s->has_world) {
    world_tick(s, d, R);
    const double *gb = (const double *)s->gyro_bias;
    for (int i = 0; i < 3; i++) w[i] = w[i] + gb[i];
  }
  if (s->ahrs_noise_on) {
    double n[6];
    for (int i = 0; i < 6; i++) n[i] = gauss(s->rng);
    double a[3] = {n[0] * s->ahrs_att_sd, n[1] * s->ahrs_att_sd, n[2] * s->ahrs_att_sd};
    double S[9] = {0.0, -a[2], a[1], a[2], 0.0, -a[0], -a[1], a[0], 0.0};
    double RS[9];
    mat3_mul(R, S, RS);
    for (int i = 0; i < 9; i++) R[i] = R[i] + RS[i];
    for (int i = 0; i < 3; i++) w[i] = w[i] + n[3 + i] * s->ahrs_gyro_sd;
  }
  const double *bias = (const double *)s->ahrs_world;
  if (bias[0] != 0.0 || bias[1] != 0.0) { /* it believes it rolled/pitched by the bias: R Rx Ry */
    double E[9], RE[9];
    small_rotation(bias[0], bias[1], E);
    mat3_mul(R, E, RE);
    memcpy(R, RE, sizeof R);
  }
  double f[16];
  autopilot_update(s, R, w, f);
  double *thr = (double *)s->rotor_throttle;
  for (int k = 0; k < s->nrot; k++) thr[k] = f[k];
  if (s->has_world) {
    const double *gain = (const double *)s->build_gain;
    for (int k = 0; k < s->nrot; k++) f[k] = f[k] * gain[k];
    if (s->thrust_noise_on) {
      double z[16];
      for (int k = 0; k < s->nrot; k++) z[k] = gauss(s->rng_world);
      for (int k = 0; k < s->nrot; k++) f[k] = f[k] * (1.0 + s->thrust_noise * z[k]);
    }
    for (int k = 0; k < s->nrot; k++) f[k] = clampd(f[k], 0.0, s->rotor_max);
  }
  for (int k = 0; k < s->nrot; k++) d->ctrl[s->rotor_act[k]] = f[k];
  if (s->has_world) { /* the world's wrenches: turbulence on the base, downwash on the hands */
    memset(d->xfrc_applied, 0, 6 * sizeof(mjtNum) * (size_t)s->nbody);
    memcpy(d->xfrc_applied + 6 * s->base_body, s->ext_base, 6 * sizeof(double));
    const double *hands = (const double *)s->ext_hands;
    for (int h = 0; h < 2; h++)
      for (int i = 0; i < 3; i++) d->xfrc_applied[6 * s->hand_body[h] + i] = hands[3 * h + i];
  }
}

/* ------------------------------------------------------------ motion capture */

/* The buffer of samples and the velocity filter (MotionCapture._buffer, read): a ring of the
 * newest SAM_MOCAP_DEPTH samples (capture t, delivery t, p (3), quat (4)), the oldest dropped as
 * the deque drops it. Python's reference periods push into it too (NativeInner.mocap_push). */
static void ring_push(sam_inner *s, const double row[9]) {
  memcpy(s->mocap_ring + 9 * s->ring_head, row, 9 * sizeof(double));
  s->ring_head = (s->ring_head + 1) % SAM_MOCAP_DEPTH;
  if (s->ring_n < SAM_MOCAP_DEPTH) s->ring_n++;
}

/* the newest capture delivered by t (MotionCapture.read): p, quat, v of the filter after it */
int sam_mocap_read(sam_inner *s, double t, double *out) {
  for (int j = 0; j < s->ring_n; j++) {
    const double *r = s->mocap_ring + 9 * ((s->ring_head - 1 - j + 2 * SAM_MOCAP_DEPTH) % SAM_MOCAP_DEPTH);
    if (!(r[1] <= t + 1e-12)) continue;
    double ts = r[0];
    if (ts > s->m_delivered) {
      if (s->m_have) {
        double gap = ts - s->m_delivered, x = gap / 0.03;
        double alpha = x < 1.0 ? x : 1.0;
        for (int i = 0; i < 3; i++) {
          double v_raw = (r[2 + i] - s->m_p[i]) / gap;
          s->m_v[i] = s->m_v[i] + alpha * (v_raw - s->m_v[i]);
        }
      }
      memcpy(s->m_p, r + 2, 3 * sizeof(double));
      memcpy(s->m_q, r + 5, 4 * sizeof(double));
      s->m_delivered = ts;
      s->m_have = 1;
    }
    break;
  }
  memcpy(out, s->m_p, 3 * sizeof(double));
  memcpy(out + 3, s->m_q, 4 * sizeof(double));
  memcpy(out + 7, s->m_v, 3 * sizeof(double));
  return 10;
}

/* the samples due in (t0, now], interpolated between the chunk's two states (MotionCapture.sample) */
static void sample_mocap(sam_inner *s, const mjData *d) {
  double t1 = d->time;
  const double *p1 = d->qpos + s->base_qpos, *q1 = d->qpos + s->base_qpos + 3;
  while (s->next_sample_t <= t1 + 1e-9) {
    double ts = s->next_sample_t > s->t0 ? s->next_sample_t : s->t0;
    double a = t1 > s->t0 ? (ts - s->t0) / (t1 - s->t0) : 1.0;
    double dot = s->q0[0] * q1[0] + s->q0[1] * q1[1] + s->q0[2] * q1[2] + s->q0[3] * q1[3];
    double sign = dot >= 0.0 ? 1.0 : -1.0;
    double q[4], p[3];
    for (int i = 0; i < 4; i++) q[i] = (1.0 - a) * s->q0[i] + a * (sign * q1[i]);
    double nq = sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    for (int i = 0; i < 4; i++) q[i] = q[i] / nq;
    for (int i = 0; i < 3; i++) p[i] = (1.0 - a) * s->p0[i] + a * p1[i];
    s->next_sample_t += s->mocap_period;
    if (s->dropout_on && uniform(s->rng_world) < s->dropout) {
      s->dropped += 1;
      continue;
    }
    double np_[3], dth[3];
    for (int i = 0; i < 3; i++) np_[i] = gauss(s->rng);
    for (int i = 0; i < 3; i++) dth[i] = gauss(s->rng);
    for (int i = 0; i < 3; i++) p[i] = p[i] + np_[i] * s->mocap_pos_sd;
    double w2 = 1.0, x2 = 0.5 * (dth[0] * s->mocap_att_sd), y2 = 0.5 * (dth[1] * s->mocap_att_sd),
           z2 = 0.5 * (dth[2] * s->mocap_att_sd);
    double w1 = q[0], x1 = q[1], y1 = q[2], z1 = q[3];
    double r[4] = {
        w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
        w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
        w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
        w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2,
    };
    double late = s->mocap_latency;
    if (s->jitter_on) late += fabs(s->jitter_sd * gauss(s->rng_world));
    double nr = sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2] + r[3] * r[3]);
    double row[9] = {ts, ts + late, p[0], p[1], p[2], r[0] / nr, r[1] / nr, r[2] / nr, r[3] / nr};
    ring_push(s, row);
  }
}

static void chunk_start(sam_inner *s, const mjData *d) {
  s->t0 = d->time;
  memcpy(s->p0, d->qpos + s->base_qpos, 3 * sizeof(double));
  memcpy(s->q0, d->qpos + s->base_qpos + 3, 4 * sizeof(double));
}

static void keep_forward(sam_inner *s, const double *xmat, const double *sensordata, const double *site_xpos,
                         const double *xpos) {
  memcpy(s->prev_R, xmat + 9 * s->base_body, 9 * sizeof(double));
  memcpy(s->prev_gyro, sensordata + s->gyro_adr, 3 * sizeof(double));
  for (int h = 0; h < 2; h++) memcpy(s->prev_palm + 3 * h, site_xpos + 3 * s->palm_site[h], 3 * sizeof(double));
  memcpy(s->prev_base, xpos + 3 * s->base_body, 3 * sizeof(double));
}

/* ----------------------------------------------------------------- the period */

/* before mj_step(nstep = end - step): the period's figures from the Python side, in[]: its first
 * and end step, the motion capture's next sample time, the autopilot's saturation state
 * (saturated, count, thrust), whether a new command comes and the command (native.py's
 * _command_values); keep what the last forward pass computed (the ticks of the period's first
 * step read it, as the reference's do) and arm this state on this thread */
int sam_arm(sam_inner *s, const double *in) {
  if (s->size != (int)sizeof(sam_inner)) return -1;
  s->step = (long)in[0];
  s->period_end = (long)in[1];
  s->next_sample_t = in[2];
  s->dropped = 0;
  s->saturated = in[3] != 0.0;
  s->saturation_count = (long)in[4];
  s->thrust_n = in[5];
  if (in[6] != 0.0) memcpy(s->cmd, in + 7, 6 * sizeof(double));
  keep_forward(s, (const double *)s->xmat_ptr, (const double *)s->sensordata_ptr, (const double *)s->site_xpos_ptr,
               (const double *)s->xpos_ptr);
  s->calls = 0;
  s->switch_i = 0;
  s->ap_i = 0;
  s->crane_i = 1; /* the first chunk's suspension point was set by Python before the step */
  s->period_start = s->step;
  s->last_d = NULL;
  armed = s;
  return 0;
}

void sam_control(const mjModel *m, mjData *d) {
  (void)m;
  sam_inner *s = armed;
  if (s == NULL || (void *)d->ctrl != s->ctrl_ptr || s->step >= s->period_end) return;
  s->last_d = d;
  long k = s->step;
  int bus = clock_ticks(k, s->bus_every, s->bus_period_ns, s->dt_ns);
  int ap = clock_ticks(k, s->ap_every, s->ap_period_ns, s->dt_ns);
  if (k == s->period_start) {
    chunk_start(s, d);
    if (bus) bus_tick(s, d);
    if (ap) autopilot_tick(s, d);
  } else if (bus || ap) {
    sample_mocap(s, d); /* the last chunk's samples, then this chunk's ticks */
    if (bus) bus_tick(s, d);
    if (ap) autopilot_tick(s, d);
    chunk_start(s, d);
  }
  keep_forward(s, d->xmat, d->sensordata, d->site_xpos, d->xpos); /* for the next step's ticks */
  /* a crane's suspension point for the chunk that starts at the next step (its forward pass reads it) */
  long next = k + 1;
  if (s->crane_mocap >= 0 && next < s->period_end &&
      (clock_ticks(next, s->bus_every, s->bus_period_ns, s->dt_ns) ||
       clock_ticks(next, s->ap_every, s->ap_period_ns, s->dt_ns)) &&
      s->crane_i < s->n_crane) {
    memcpy(d->mocap_pos + 3 * s->crane_mocap, s->crane_pos + 3 * s->crane_i, 3 * sizeof(double));
    s->crane_i++;
  }
  s->step = next;
  s->calls++;
}

/* after the step: the last chunk's samples (the state is at the period's end now); disarm; what
 * Python reads back: steps run, next sample time, samples dropped, saturated, saturation count,
 * thrust */
int sam_finish(sam_inner *s, double *out) {
  armed = NULL;
  if (s->last_d != NULL) sample_mocap(s, (const mjData *)s->last_d);
  s->last_d = NULL;
  out[0] = (double)s->calls;
  out[1] = s->next_sample_t;
  out[2] = (double)s->dropped;
  out[3] = (double)s->saturated;
  out[4] = (double)s->saturation_count;
  out[5] = s->thrust_n;
  return 0;
}

/* ----------------------------------------------------------------- the sensors */

/* roll, pitch, yaw (ZYX) of the quaternion q (w x y z), normalised first (simulator._euler) */
static void euler_of_quat(const double *q, double *out) {
  double w = q[0], x = q[1], y = q[2], z = q[3];
  double n = sqrt(w * w + x * x + y * y + z * z);
  w = w / n, x = x / n, y = y / n, z = z / n;
  double r00 = 1 - 2 * (y * y + z * z), r10 = 2 * (x * y + w * z), r20 = 2 * (x * z - w * y);
  double r21 = 2 * (y * z + w * x), r22 = 1 - 2 * (x * x + y * y);
  out[0] = atan2(r21, r22);
  out[1] = asin(clampd(-r20, -1.0, 1.0));
  out[2] = atan2(r10, r00);
}

/* the A3's attitude: the body's, seen through its roll/pitch bias, R Rx(roll) Ry(pitch) */
static void ahrs_euler(const double *q, const double *bias, double *out) {
  if (bias[0] == 0.0 && bias[1] == 0.0) {
    euler_of_quat(q, out);
    return;
  }
  double w = q[0], x = q[1], y = q[2], z = q[3];
  double n = sqrt(w * w + x * x + y * y + z * z);
  w = w / n, x = x / n, y = y / n, z = z / n;
  double R[9] = {1 - 2 * (y * y + z * z), 2 * (x * y - w * z),     2 * (x * z + w * y),
                 2 * (x * y + w * z),     1 - 2 * (x * x + z * z), 2 * (y * z - w * x),
                 2 * (x * z - w * y),     2 * (y * z + w * x),     1 - 2 * (x * x + y * y)};
  double E[9], M[9];
  small_rotation(bias[0], bias[1], E);
  mat3_mul(R, E, M);
  out[0] = atan2(M[7], M[8]);
  out[1] = asin(clampd(-M[6], -1.0, 1.0));
  out[2] = atan2(M[3], M[0]);
}

/* the sensors' and the world's values now, before any noise, at the offsets of native.READ */
int sam_read(const sam_inner *s, double *out) {
  const double *qpos = (const double *)s->qpos_ptr, *qvel = (const double *)s->qvel_ptr;
  const double *sens = (const double *)s->sensordata_ptr, *force = (const double *)s->actuator_force_ptr;
  memcpy(out + SAM_READ_GYRO, sens + s->gyro_adr, 3 * sizeof(double));
  for (int i = 0; i < 12; i++) out[SAM_READ_Q_LB + i] = qpos[s->qlb_qpos[i]];
  for (int i = 0; i < 12; i++) out[SAM_READ_DQ_LB + i] = qvel[s->qlb_qvel[i]];
  memcpy(out + SAM_READ_MOTORS, s->servo_q, 14 * sizeof(double));
  memcpy(out + SAM_READ_HAND, s->hand_closure, 2 * sizeof(double));
  out[SAM_READ_TENSION] = s->tension_adr >= 0 ? fabs(sens[s->tension_adr]) : 0.0;
  const double *quat = qpos + s->base_qpos + 3;
  ahrs_euler(quat, (const double *)s->ahrs_world, out + SAM_READ_AHRS_EULER);
  const double *thr = (const double *)s->rotor_throttle;
  for (int k = 0; k < s->nrot; k++) {
    double f = force[s->rotor_act[k]];
    out[SAM_READ_ROTOR_SPEED + k] = sqrt(clampd(f / s->rotor_max, 0.0, 1.0));
    out[SAM_READ_ROTOR_CMD + k] = clampd(thr[k] / s->rotor_max, 0.0, 1.0);
    out[SAM_READ_ROTOR_THRUST + k] = f;
  }
  memcpy(out + SAM_READ_P, qpos + s->base_qpos, 3 * sizeof(double));
  memcpy(out + SAM_READ_QUAT, quat, 4 * sizeof(double));
  euler_of_quat(quat, out + SAM_READ_EULER);
  memcpy(out + SAM_READ_V, qvel + s->base_qvel, 3 * sizeof(double));
  memcpy(out + SAM_READ_W, qvel + s->base_qvel + 3, 3 * sizeof(double));
  out[SAM_READ_GENERATOR] = s->generator_qpos >= 0 ? qpos[s->generator_qpos] : 0.0;
  out[SAM_READ_GENERATOR + 1] = s->generator_qvel >= 0 ? qvel[s->generator_qvel] : 0.0;
  return SAM_READ_SIZE;
}

/* Simulator.state in C: the motion capture's newest delivered sample (sam_mocap_read) and the
 * noise on the values of sam_read, in the reference's order and from the same
 * generators: the gyro's (with the world's bias), the A3 telemetry's attitude (its own stream,
 * drawn even at zero spread, as numpy does), the encoders', the load cell's (only while the rope
 * pulls). Each draw as numpy's normal(0, sd): 0 + sd z, added to the value. */
int sam_sense(sam_inner *s, double t, double *out) {
  sam_read(s, out);
  double *m = out + SAM_READ_MOCAP_P; /* p, quat, v of the motion capture; then its euler and age */
  sam_mocap_read(s, t, m);
  euler_of_quat(out + SAM_READ_MOCAP_QUAT, out + SAM_READ_MOCAP_EULER);
  out[SAM_READ_MOCAP_AGE] = t - s->m_delivered;
  double *g = out + SAM_READ_GYRO;
  if (s->gyro_sd > 0.0)
    for (int i = 0; i < 3; i++) g[i] = g[i] + (0.0 + s->gyro_sd * gauss(s->rng));
  if (s->has_world) {
    const double *gb = (const double *)s->gyro_bias;
    for (int i = 0; i < 3; i++) g[i] = g[i] + gb[i];
  }
  double *a = out + SAM_READ_AHRS_EULER;
  for (int i = 0; i < 3; i++) a[i] = a[i] + (0.0 + s->ahrs_att_sd * gauss(s->rng_telemetry));
  if (s->enc_sd > 0.0) {
    double *q = out + SAM_READ_Q_LB;
    for (int i = 0; i < 12; i++) q[i] = q[i] + (0.0 + s->enc_sd * gauss(s->rng));
  }
  double f = out[SAM_READ_TENSION];
  out[SAM_READ_TENSION] = f != 0.0 ? f + (0.0 + s->cell_sd * gauss(s->rng)) : 0.0;
  return SAM_READ_SIZE;
}

/* The world's truth of one log row (Simulator.truth, samavatar.record.log's row) at the offsets
 * of native.TRUTH, at time t. The thrust is summed in order (as numpy sums six values). */
int sam_truth(const sam_inner *s, double t, double *out) {
  const double *qpos = (const double *)s->qpos_ptr, *qvel = (const double *)s->qvel_ptr;
  const double *sens = (const double *)s->sensordata_ptr, *force = (const double *)s->actuator_force_ptr;
  out[SAM_TRUTH_T_S] = t;
  memcpy(out + SAM_TRUTH_P_W, qpos + s->base_qpos, 3 * sizeof(double));
  euler_of_quat(qpos + s->base_qpos + 3, out + SAM_TRUTH_EULER_RAD);
  memcpy(out + SAM_TRUTH_V_W, qvel + s->base_qvel, 3 * sizeof(double));
  memcpy(out + SAM_TRUTH_W_B, qvel + s->base_qvel + 3, 3 * sizeof(double));
  out[SAM_TRUTH_TETHER_TENSION_N] = s->tension_adr >= 0 ? fabs(sens[s->tension_adr]) : 0.0;
  double thrust = 0.0;
  for (int k = 0; k < s->nrot; k++) thrust += force[s->rotor_act[k]];
  out[SAM_TRUTH_THRUST_N] = thrust;
  for (int k = 0; k < SAM_TRUTH_ROTORS; k++) out[SAM_TRUTH_ROTOR_THRUST_N + k] = k < s->nrot ? force[s->rotor_act[k]] : 0.0;
  out[SAM_TRUTH_GENERATOR_POS_M] = s->generator_qpos >= 0 ? qpos[s->generator_qpos] : 0.0;
  out[SAM_TRUTH_GENERATOR_VEL_M_S] = s->generator_qvel >= 0 ? qvel[s->generator_qvel] : 0.0;
  const double *p = s->radial_site >= 0 ? (const double *)s->site_xpos_ptr + 3 * s->radial_site
                                        : (const double *)s->xpos_ptr + 3 * s->base_body;
  out[SAM_TRUTH_RADIAL_M] = hypot(p[0] - s->radial_c[0], p[1] - s->radial_c[1]);
  for (int i = 0; i < 12; i++) out[SAM_TRUTH_Q_LB + i] = qpos[s->qlb_qpos[i]];
  return SAM_TRUTH_SIZE;
}

/* sam_truth, then what the sensors said (sam_sense's output: the motion capture's position and
 * attitude, the load cell, the motors, the hands) at the offsets of native.SENSED and, if
 * command, the command flown now and whether the autopilot saturated (native.COMMANDED) */
int sam_row(const sam_inner *s, double t, const double *sensed, double *out, int command) {
  sam_truth(s, t, out);
  memcpy(out + SAM_ROW_P_MEAS_W, sensed + SAM_READ_MOCAP_P, 3 * sizeof(double));
  memcpy(out + SAM_ROW_EULER_MEAS_RAD, sensed + SAM_READ_MOCAP_EULER, 3 * sizeof(double));
  out[SAM_ROW_TETHER_MEAS_N] = sensed[SAM_READ_TENSION];
  memcpy(out + SAM_ROW_Q_MOTORS_RAD, sensed + SAM_READ_MOTORS, 14 * sizeof(double));
  memcpy(out + SAM_ROW_HAND_CLOSURE, sensed + SAM_READ_HAND, 2 * sizeof(double));
  if (command) {
    memcpy(out + SAM_ROW_COMMAND, s->cmd, 5 * sizeof(double));
    out[SAM_ROW_COMMAND + 5] = s->saturated ? 1.0 : 0.0;
  }
  return SAM_ROW_HEAD;
}
