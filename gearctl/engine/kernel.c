/* gearctl engine kernel: fixed-step RK4 over excitation periods with exact events.
 *
 * Included after the CasADi-generated model functions (same translation unit, so the compiler
 * inlines them) and after the size macros NX, NP, NU, NG, NE, NJ, NW (see gearctl/engine/build.py):
 *
 *   gc_e  (t, p, tm)                -> E                the time-and-parameter parts of the field
 *   gc_f  (E, t, x, p, u, sig, tm)  -> f, y2            the mode-frozen field and the squared output
 *   gc_fa (E, t, x, p, u, sig, tm)  -> f, y2, A         ... with A = df/dx
 *   gc_fs (t, x, p, u, sig, tm)     -> f, y2, A, B      ... with B = df/d(p, u), E computed inside
 *   gc_g  (t, x, p, u)              -> g                the state switching functions
 *   gc_T  (p)                       -> T                the excitation period
 *   gc_j  (p)                       -> J (3 x NJ)       rate, phase at t = 0, jump phase of each jump in time
 *
 * One step of the grid (h = T/N, local time t_k = k h within each period) is split
 *   - at the jumps in time that fall inside it (known from gc_j), and
 *   - at every sign change of a switching function g_i over the step, located to machine precision on
 *     the step's own map (Illinois regula falsi on theta -> g_i(t + theta dt, RK4(x, theta dt))),
 * and every piece is one classical RK4 step of the field frozen in that piece's mode (sides sig_i,
 * jumps selected at the piece's midpoint tm), which is smooth there: steps without an event cost one
 * RK4 step, with the time parts E read from a table built once per period. Tangents S (columns: d/dx0,
 * and with sensitivities d/dp, d/du) are carried through the same pieces by the variational RK4 step;
 * the field is continuous across a switching, so the saltation matrix is the identity.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#define NC_MAX (NX + NP + NU)
#define INLINE static inline __attribute__((always_inline))
#define MAX_JUMPS 256
#define MAX_EVENTS_PER_STEP 16

typedef struct {
  const double *p, *u;
  double sig[NG > 0 ? NG : 1];
  double w[NW];
} lane_t;

INLINE void call_e(lane_t *L, double t, double tm, double *E) {
  const double *arg[3] = {&t, L->p, &tm};
  double *res[1] = {E};
  gc_e(arg, res, 0, L->w, 0);
}

INLINE void call_f(lane_t *L, const double *E, double t, const double *x, double tm, double *f, double *y2,
                   double *A) {
  const double *arg[7] = {E, &t, x, L->p, L->u, L->sig, &tm};
  double *res[3] = {f, y2, A};
  if (A) gc_fa(arg, res, 0, L->w, 0);
  else gc_f(arg, res, 0, L->w, 0);
}

INLINE void call_fs(lane_t *L, double t, const double *x, double tm, double *f, double *y2, double *A, double *B) {
  const double *arg[6] = {&t, x, L->p, L->u, L->sig, &tm};
  double *res[4] = {f, y2, A, B};
  gc_fs(arg, res, 0, L->w, 0);
}

INLINE void call_g(lane_t *L, double t, const double *x, double *g) {
#if NG > 0
  const double *arg[4] = {&t, x, L->p, L->u};
  double *res[1] = {g};
  gc_g(arg, res, 0, L->w, 0);
#endif
}

/* Stage derivative of the tangent: K = A S (+ B in the parameter columns). */
INLINE void tangent_rate(const double *A, const double *B, const double *S, int nc, double *K) {
  for (int c = 0; c < nc; c++)
    for (int i = 0; i < NX; i++) {
      double s = 0;
      for (int j = 0; j < NX; j++) s += A[i + NX * j] * S[j + NX * c];
      if (B && c >= NX) s += B[i + NX * (c - NX)];
      K[i + NX * c] = s;
    }
}

/* One RK4 piece of length dt from (t, x) in the lane's frozen mode. E3 (3 x NE: at t, t + dt/2, t + dt)
 * may be given (the table), else the time parts are computed, except those at the start or end given in
 * E_start, E_end (a piece that starts or ends on the grid). S (NX x nc) is advanced in place when nc > 0;
 * sens: the columns after the first NX are d/d(p, u) (direct path, gc_fs). */
INLINE void rk4_piece(lane_t *L, const double *E3, double t, double dt, double tm, const double *x, double *x1,
                      double *q, double *S, const int nc, const int sens, const double *E_start,
                      const double *E_end) {
  double Eb[3 * (NE > 0 ? NE : 1)];
  const double *E = E3;
  if (!E && !sens) { /* the time parts at the piece's start, middle and end (some known from the table) */
    if (E_start) memcpy(Eb, E_start, sizeof(double) * NE);
    else call_e(L, t, tm, Eb);
    call_e(L, t + 0.5 * dt, tm, Eb + NE);
    if (E_end) memcpy(Eb + 2 * NE, E_end, sizeof(double) * NE);
    else call_e(L, t + dt, tm, Eb + 2 * NE);
    E = Eb;
  }
  double k1[NX], k2[NX], k3[NX], k4[NX], xs[NX], y1, y2, y3, y4;
  double A[NX * NX], B[NX * (NP + NU) > 0 ? NX * (NP + NU) : 1];
  double K1[NX * NC_MAX], K2[NX * NC_MAX], K3[NX * NC_MAX], K4[NX * NC_MAX], Ss[NX * NC_MAX];
  const double hh = 0.5 * dt, h6 = dt * (1.0 / 6.0);
/* one stage: the field at (ts, xs) (and the tangent's rate at Ss) */
#define STAGE(k, y, K, ts, ei, Sin)                                              \
  if (sens) call_fs(L, ts, xs, tm, k, &y, A, B);                                 \
  else call_f(L, E + (ei) * NE, ts, xs, tm, k, &y, nc ? A : 0);                  \
  if (nc) tangent_rate(A, sens ? B : 0, Sin, nc, K);
  for (int i = 0; i < NX; i++) xs[i] = x[i];
  STAGE(k1, y1, K1, t, 0, S)
  for (int i = 0; i < NX; i++) xs[i] = x[i] + hh * k1[i];
  for (int i = 0; i < NX * nc; i++) Ss[i] = S[i] + hh * K1[i];
  STAGE(k2, y2, K2, t + hh, 1, Ss)
  for (int i = 0; i < NX; i++) xs[i] = x[i] + hh * k2[i];
  for (int i = 0; i < NX * nc; i++) Ss[i] = S[i] + hh * K2[i];
  STAGE(k3, y3, K3, t + hh, 1, Ss)
  for (int i = 0; i < NX; i++) xs[i] = x[i] + dt * k3[i];
  for (int i = 0; i < NX * nc; i++) Ss[i] = S[i] + dt * K3[i];
  STAGE(k4, y4, K4, t + dt, 2, Ss)
#undef STAGE
  for (int i = 0; i < NX; i++) x1[i] = x[i] + h6 * (k1[i] + 2 * (k2[i] + k3[i]) + k4[i]);
  *q += h6 * (y1 + 2 * (y2 + y3) + y4);
  for (int i = 0; i < NX * nc; i++) S[i] += h6 * (K1[i] + 2 * (K2[i] + K3[i]) + K4[i]);
}

/* Index of the first switching function whose sign at g disagrees with its side, or -1. */
INLINE int crossed(const lane_t *L, const double *g) {
  for (int i = 0; i < NG; i++)
    if ((L->sig[i] > 0 && g[i] < 0) || (L->sig[i] < 0 && g[i] > 0)) return i;
  return -1;
}

/* The fraction theta in (0, 1] of the piece at which g_i first reaches zero along the piece's own RK4 map:
 * regula falsi with the Anderson-Bjorck weights, until theta is known to 1e-12 (the field is continuous, so
 * an error d in the switching instant moves the state by O(d^2): far below rounding). ga, gb: g_i at the ends. */
static double locate(lane_t *L, int i, double t, double dt, double tm, const double *x, double ga, double gb,
                     const double *E_start) {
  double a = 0.0, fa = ga, b = 1.0, fb = gb, th = 1.0, x1[NX], q, g[NG > 0 ? NG : 1];
  const double small = 1e-15 * (fabs(ga) + fabs(gb));
  for (int it = 0; it < 60; it++) {
    th = b - fb * (b - a) / (fb - fa);
    if (!(th > a && th < b)) th = 0.5 * (a + b);
    q = 0;
    rk4_piece(L, 0, t, th * dt, tm, x, x1, &q, 0, 0, 0, E_start, 0);
    call_g(L, t + th * dt, x1, g);
    double f = g[i];
    if (fabs(f) <= small) return th;
    if ((f > 0) == (fb > 0)) {
      double m = 1.0 - f / fb;
      fa *= m > 0 ? m : 0.5;
      b = th; fb = f;
    } else {
      a = b; fa = fb; b = th; fb = f;
    }
    if (fabs(b - a) <= 1e-12) break;
  }
  return b; /* the end of the bracket on the new side */
}

/* Integrate [t, t + dt] in the lane's smooth time piece, splitting at the switchings. */
INLINE int piece(lane_t *L, const double *E3, double t, double dt, double tm, double *x, double *q, double *S,
                 int nc, int sens, long *events, const double *g_known) {
  double x1[NX], g[NG > 0 ? NG : 1], ga[NG > 0 ? NG : 1], S0[NX * NC_MAX];
  double done = 0.0;
  int use_table = E3 != 0;
  for (int ev = 0; ev <= MAX_EVENTS_PER_STEP; ev++) {
    double rest = dt - done, q1 = 0;
    int i = -1;
    if (ev == 0 && g_known) { /* the whole step was taken already and crossed */
      memcpy(g, g_known, sizeof(double) * (NG > 0 ? NG : 1));
      i = crossed(L, g);
    } else {
      if (nc) memcpy(S0, S, sizeof(double) * NX * nc);
      rk4_piece(L, use_table ? E3 : 0, t + done, rest, tm, x, x1, &q1, S0, nc, sens, 0, E3 ? E3 + 2 * NE : 0);
      if (NG > 0) {
        call_g(L, t + dt, x1, g);
        i = crossed(L, g);
      }
    }
    if (i < 0) {
      memcpy(x, x1, sizeof(double) * NX);
      if (nc) memcpy(S, S0, sizeof(double) * NX * nc);
      *q += q1;
      return 0;
    }
    /* the earliest crossing among those that crossed */
    call_g(L, t + done, x, ga);
    double th = 2.0;
    int first = -1;
    for (int j = 0; j < NG; j++) {
      if (!((L->sig[j] > 0 && g[j] < 0) || (L->sig[j] < 0 && g[j] > 0))) continue;
      double tj = locate(L, j, t + done, rest, tm, x, ga[j], g[j], use_table ? E3 : 0);
      if (tj < th) { th = tj; first = j; }
    }
    q1 = 0;
    rk4_piece(L, 0, t + done, th * rest, tm, x, x1, &q1, S, nc, sens, use_table ? E3 : 0, 0);
    memcpy(x, x1, sizeof(double) * NX);
    *q += q1;
    L->sig[first] = -L->sig[first];
    done += th * rest;
    use_table = 0;
    (*events)++;
    if (done >= dt * (1 - 1e-15)) return 0;
  }
  return 1; /* too many events in one step */
}

static int cmp_double(const void *a, const void *b) {
  double d = *(const double *)a - *(const double *)b;
  return (d > 0) - (d < 0);
}

/* The jump instants in (0, T) of the local time, sorted; returns their number. */
static int jumps_in_period(lane_t *L, double T, double *out) {
  int n = 0;
#if NJ > 0
  double J[3 * NJ];
  const double *arg[1] = {L->p};
  double *res[1] = {J};
  gc_j(arg, res, 0, L->w, 0);
  const double twopi = 6.283185307179586;
  for (int j = 0; j < NJ; j++) {
    double rate = J[3 * j], c = J[3 * j + 1], ph = J[3 * j + 2];
    if (rate == 0) continue;
    double lo = rate > 0 ? c : c + rate * T, hi = rate > 0 ? c + rate * T : c; /* theta over [0, T] */
    for (double m = ceil(lo / twopi - ph); m <= floor(hi / twopi - ph) && n < MAX_JUMPS; m++) {
      double tj = (twopi * (m + ph) - c) / rate;
      if (tj > 0 && tj < T) out[n++] = tj;
    }
  }
  qsort(out, n, sizeof(double), cmp_double);
#endif
  return n;
}

static void period_of(lane_t *L, double *T) {
  const double *arg[1] = {L->p};
  double *res[1] = {T};
  gc_T(arg, res, 0, L->w, 0);
}

/* Modified Gram-Schmidt of the NX x NX tangent in place; adds ln|R_ii| to logs. */
static void renormalise(double *S, double *logs) {
  for (int c = 0; c < NX; c++) {
    double *v = S + NX * c;
    for (int d = 0; d < c; d++) {
      const double *e = S + NX * d;
      double dot = 0;
      for (int i = 0; i < NX; i++) dot += e[i] * v[i];
      for (int i = 0; i < NX; i++) v[i] -= dot * e[i];
    }
    double r = 0;
    for (int i = 0; i < NX; i++) r += v[i] * v[i];
    r = sqrt(r);
    logs[c] += log(r);
    for (int i = 0; i < NX; i++) v[i] /= r;
  }
}

/* Per-lane state of the driver. */
typedef struct {
  lane_t L;
  double *x, *S, *logs, *table, T, h, q, jt[MAX_JUMPS];
  long l, i, j, j_prev, until_sample, ev;
  int nj, stat;
} run_t;

/* A new period of lane r: its parameters, period, jumps and time table (kept while they stay the same). */
INLINE void new_period(run_t *r, long N, const double *P, long p_periods) {
  lane_t *L = &r->L;
  int same = r->j_prev >= 0 && p_periods == 0;
  if (p_periods > 0) L->p = P + NP * (r->l * p_periods + r->j);
  if (!same) {
    period_of(L, &r->T);
    r->h = r->T / N;
    r->nj = jumps_in_period(L, r->T, r->jt);
    for (long s = 0; s < N; s++) {
      double tk = s * r->h, tm = tk + 0.5 * r->h;
      call_e(L, tk, tm, r->table + (3 * s) * NE);
      call_e(L, tm, tm, r->table + (3 * s + 1) * NE);
      call_e(L, tk + r->h, tm, r->table + (3 * s + 2) * NE);
    }
  }
  if (r->j_prev < 0) {
    double g[NG > 0 ? NG : 1];
    call_g(L, r->i * r->h, r->x, g);
    for (int c = 0; c < NG; c++) L->sig[c] = g[c] < 0 ? -1.0 : 1.0;
  }
  r->j_prev = r->j;
}

/* Whether a jump in time falls strictly inside the current step of lane r. */
INLINE int jump_inside(const run_t *r, double t0, double t1) {
  for (int a = 0; a < r->nj; a++)
    if (r->jt[a] > t0 + 1e-12 * r->h && r->jt[a] < t1 - 1e-12 * r->h) return 1;
  return 0;
}

/* The current step of lane r through its pieces (jumps in time and switchings). */
INLINE int slow_step(run_t *r, double t0, double t1, const long nc, const int sens, const double *g_known) {
  if (!jump_inside(r, t0, t1))
    return piece(&r->L, sens ? 0 : r->table + 3 * r->i * NE, t0, r->h, t0 + 0.5 * r->h, r->x, &r->q, r->S, nc, sens,
                 &r->ev, g_known) ? 2 : 0;
  double ta = t0;
  int a = 0;
  while (a < r->nj && r->jt[a] <= t0 + 1e-12 * r->h) a++;
  while (ta < t1) {
    double tb = (a < r->nj && r->jt[a] < t1 - 1e-12 * r->h) ? r->jt[a++] : t1;
    if (piece(&r->L, 0, ta, tb - ta, 0.5 * (ta + tb), r->x, &r->q, r->S, nc, sens, &r->ev, 0)) return 2;
    ta = tb;
  }
  return 0;
}

/* The plain RK4 step of each lane of the group, as generated code (gc_step<GROUP>[s]: the lanes' steps in
 * one straight-line block, which the compiler interleaves; gc_step1[s] for a partial group). */
INLINE void plain_steps(run_t *R, int G, const long nc, double (*x1)[NX], double *q, double (*g1)[NG > 0 ? NG : 1],
                        double (*S1)[NX * NX]) {
  const double *arg[8 * GROUP];
  double *res[4 * GROUP], tt[GROUP], hh[GROUP], w[NW];
  const int na = nc ? 8 : 7, nr = nc ? 4 : 3;
  for (int g = 0; g < G; g++) {
    run_t *r = &R[g];
    tt[g] = r->i * r->h;
    hh[g] = r->h;
    const double **a = arg + na * g;
    double **o = res + nr * g;
    a[0] = r->table + 3 * r->i * NE; a[1] = &tt[g]; a[2] = &hh[g]; a[3] = r->x; a[4] = r->L.p; a[5] = r->L.u;
    a[6] = r->L.sig;
    o[0] = x1[g]; o[1] = &q[g]; o[2] = g1[g];
    if (nc) { a[7] = r->S; o[3] = S1[g]; }
  }
  if (G == GROUP) {
    if (nc) gc_step4s(arg, res, 0, w, 0);
    else gc_step4(arg, res, 0, w, 0);
  } else {
    for (int g = 0; g < G; g++) {
      if (nc) gc_step1s(arg + na * g, res + nr * g, 0, w, 0);
      else gc_step1(arg + na * g, res + nr * g, 0, w, 0);
    }
  }
}

/* GROUP lanes advance together: each step is first taken as one plain RK4 step of every lane (plain_steps);
 * a lane whose step has a jump in time inside, or whose switching functions changed sign over it, redoes
 * that step through its pieces (slow_step). */
INLINE void run_group(run_t *R, int G, long N, long count, const double *P, long p_periods, const long nc,
                      const int sens, int lyap, long every, double *samples, double *quad, long periods,
                      long n_samples) {
  double x1[GROUP][NX], q1[GROUP], g1[GROUP][NG > 0 ? NG : 1], S1[GROUP][NX * NX];
  for (long done = 1; done <= count; done++) {
    for (int g = 0; g < G; g++)
      if (!R[g].stat && R[g].j != R[g].j_prev) new_period(&R[g], N, P, p_periods);
    /* the hot loop: while every lane is at the same step of a period without jumps in time, take plain steps
     * up to the next period end, sample or contact, with no bookkeeping in between */
    int together = !sens;
    for (int g = 0; g < G && together; g++)
      together = !R[g].stat && R[g].nj == 0 && R[g].i == R[0].i && R[g].j == R[g].j_prev;
    if (together) {
      long stretch = N - 1 - R[0].i;                       /* plain steps before the period's last one */
      if (count - done < stretch) stretch = count - done;
      if (every > 0 && R[0].until_sample - 1 < stretch) stretch = R[0].until_sample - 1;
      long s = 0;
      for (; s < stretch; s++) {
        plain_steps(R, G, nc, x1, q1, g1, S1);
        int hit = 0;
        for (int g = 0; g < G; g++) hit |= crossed(&R[g].L, g1[g]) >= 0;
        if (hit) break;
        for (int g = 0; g < G; g++) {
          run_t *r = &R[g];
          for (int c = 0; c < NX; c++) r->x[c] = x1[g][c];
          r->q += q1[g];
          if (nc) memcpy(r->S, S1[g], sizeof(double) * NX * NX);
          r->i++;
        }
      }
      done += s;
      for (int g = 0; g < G; g++) R[g].until_sample -= s;
    }
    if (!sens) plain_steps(R, G, nc, x1, q1, g1, S1);
    for (int g = 0; g < G; g++) {
      run_t *r = &R[g];
      if (r->stat) continue;
      const double h = r->h, t0 = r->i * h, t1 = t0 + h;
      const int plain = !sens && !jump_inside(r, t0, t1);
      if (plain && crossed(&r->L, g1[g]) < 0) {
        for (int c = 0; c < NX; c++) r->x[c] = x1[g][c];
        r->q += q1[g];
        if (nc) memcpy(r->S, S1[g], sizeof(double) * NX * NX);
      } else {
        r->stat = slow_step(r, t0, t1, nc, sens, plain ? g1[g] : 0);
      }
      for (int c = 0; c < NX; c++)
        if (!(fabs(r->x[c]) < 1e12)) r->stat = 1;
      if (every > 0 && --r->until_sample == 0) {
        memcpy(samples + NX * (r->l * n_samples + done / every - 1), r->x, sizeof(double) * NX);
        r->until_sample = every;
      }
      if (r->i == N - 1 || done == count) {
        quad[r->l * periods + r->j] = r->q;
        r->q = 0;
        if (lyap && nc && r->i == N - 1) renormalise(r->S, r->logs);
      }
      if (++r->i == N) { r->i = 0; r->j++; }
    }
  }
}

/* Integrate `lanes` independent trajectories over `count` grid steps, lane l from global step K0[l] (N steps
 * per period; the j-th period it touches uses the parameters P + NP * (l * p_periods + j) when p_periods > 0,
 * else P + NP * l). quad has `periods` entries per lane. Per lane, in and out: X (NX), S (NX x nc,
 * column-major; nc = 0: no tangent), logs (NX). Out: samples (every `every` steps: NX each), quad (per period
 * touched: the integral of y^2), events, status (0 ok, 1 blow-up, 2 too many events in one step). sens: the
 * tangent's columns after the first NX are d/d(p, u). lyap: renormalise S at each period end. */
static int gc_run(long lanes, long N, const double *K0, long count, double *X, const double *P, long p_periods,
                  const double *U, double *S, long nc, int sens, int lyap, double *logs, long every, double *samples,
                  double *quad, double *events, double *status, long periods) {
  const long n_samples = every > 0 ? count / every : 0;
  double *tables = (double *)malloc(sizeof(double) * GROUP * 3 * (size_t)N * (NE > 0 ? NE : 1));
  if (!tables) return -1;
  for (long base = 0; base < lanes; base += GROUP) {
    run_t R[GROUP];
    int G = lanes - base < GROUP ? (int)(lanes - base) : GROUP;
    for (int g = 0; g < G; g++) {
      run_t *r = &R[g];
      long l = base + g;
      r->l = l;
      r->L.u = U + NU * l;
      r->L.p = P + NP * (p_periods > 0 ? l * p_periods : l);
      r->x = X + NX * l;
      r->S = nc ? S + NX * nc * l : 0;
      r->logs = logs + NX * l;
      r->table = tables + g * 3 * N * (NE > 0 ? NE : 1);
      r->i = (long)K0[l] % N;
      r->j = 0;
      r->j_prev = -1;
      r->until_sample = every;
      r->ev = 0;
      r->stat = 0;
      r->q = 0;
      r->nj = 0;
    }
    if (nc == 0)
      run_group(R, G, N, count, P, p_periods, 0, 0, lyap, every, samples, quad, periods, n_samples);
    else if (!sens)
      run_group(R, G, N, count, P, p_periods, NX, 0, lyap, every, samples, quad, periods, n_samples);
    else
      run_group(R, G, N, count, P, p_periods, NC_MAX, 1, lyap, every, samples, quad, periods, n_samples);
    for (int g = 0; g < G; g++) {
      events[base + g] = (double)R[g].ev;
      status[base + g] = (double)R[g].stat;
    }
  }
  free(tables);
  return 0;
}

/* gc_run on lanes [a, b) of a packed workspace, the arrays one after another (lanes first in each):
 * K0 (lanes), X (lanes x NX), P (lanes x max(1, p_periods) x NP), U (lanes x NU), S (lanes x NX x nc),
 * logs (lanes x NX), samples (lanes x count/every x NX), quad (lanes x periods), events, status (lanes).
 * One address crosses from Python, and threads take disjoint lane ranges of the same workspace. */
__attribute__((visibility("default")))
int gc_run_packed(long lanes, long a, long b, long N, long count, long p_periods, long nc, int sens, int lyap,
                  long every, long periods, double *work) {
  const long pp = p_periods > 0 ? p_periods : 1, ns = every > 0 ? count / every : 0;
  double *K0 = work, *X = K0 + lanes, *P = X + lanes * NX, *U = P + lanes * pp * NP, *S = U + lanes * NU;
  double *logs = S + lanes * NX * nc, *samples = logs + lanes * NX, *quad = samples + lanes * ns * NX;
  double *events = quad + lanes * periods, *status = events + lanes;
  return gc_run(b - a, N, K0 + a, count, X + a * NX, P + a * pp * NP, p_periods, U + a * NU, S + a * NX * nc, nc,
                sens, lyap, logs + a * NX, every, samples + a * ns * NX, quad + a * periods, events + a, status + a,
                periods);
}
