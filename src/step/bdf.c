/*
** method = "bdf": CVODE's variable-order BDF with Newton iterations and
** local error control (docs/model.md M36-M38). The state is every node's
** position and unit quaternion, 7 numbers a node (M36); the right-hand side
** sets the rods from it, calls the sim's evaluation (rl_sim_eval: forces,
** Stokes sums) and reads u, w. The Newton systems are solved by matrix-free
** GMRES (each iteration one flow evaluation), right-preconditioned by the
** tethers' own stiffness (M37), the one stiffness GMRES alone converges
** badly on. docs/PERFORMANCE.md has the measurements behind that choice, and
** the two alternatives kept for them (RL_LINSOL_LOCAL, RL_LINSOL_DENSE).
*/
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cvode/cvode.h>
#include <cvode/cvode_bbdpre.h>
#include <nvector/nvector_serial.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunlinsol/sunlinsol_spgmr.h>
#include <sunmatrix/sunmatrix_dense.h>

#include "kernel/stokes.h"
#include "step/sim_impl.h"
#include "util/vec3.h"

struct rl_bdf {
  rl_sim *sim;
  SUNContext ctx;
  void *cv;
  N_Vector y;    /* the solver's state at t_n, the end of its last step */
  N_Vector yout; /* what CVode returns */
  SUNMatrix A;   /* dense only */
  SUNLinearSolver ls;
  int started;   /* CVodeInit done */
  int restart;   /* the rods, not y, hold the state to go on from */
  int showing;   /* the rods show a state other than y (rl_sim_show) */
  double t_prev, t_n;
  int root_on;
  double e_root;
  rl_err cb_err; /* a failure inside a callback, for after CVode returns */
  int cb_failed;
  char msg[512]; /* CVODE's last error message */
  /* counters of the solver runs before the last restart */
  long jac, lin, rej, loc;
  long setups;   /* of the tether preconditioner, this solver run */
  double *stiff; /* per node: its tethers' stiffness x the blob mobility */
};

/*
** The reductions CVODE and GMRES spend their time in (dot products, error
** norms), with eight partial sums so that they vectorise: the serial
** vector's own loops are one dependent chain, a third of a step at M = 100
** (docs/PERFORMANCE.md). A fixed order: the same result every run.
*/
static double dot8(const double *x, const double *y, const double *w, sunindextype n) {
  double s[8] = {0, 0, 0, 0, 0, 0, 0, 0};
  sunindextype i = 0;
  if (w) {
    for (; i + 8 <= n; i += 8)
      for (int k = 0; k < 8; k++) s[k] += (x[i + k] * w[i + k]) * (x[i + k] * w[i + k]);
    for (; i < n; i++) s[0] += (x[i] * w[i]) * (x[i] * w[i]);
  } else {
    for (; i + 8 <= n; i += 8)
      for (int k = 0; k < 8; k++) s[k] += x[i + k] * y[i + k];
    for (; i < n; i++) s[0] += x[i] * y[i];
  }
  return ((s[0] + s[1]) + (s[2] + s[3])) + ((s[4] + s[5]) + (s[6] + s[7]));
}

static realtype nv_dot(N_Vector x, N_Vector y) {
  return dot8(N_VGetArrayPointer(x), N_VGetArrayPointer(y), NULL, N_VGetLength(x));
}

static realtype nv_wsqrsum(N_Vector x, N_Vector w) {
  return dot8(N_VGetArrayPointer(x), NULL, N_VGetArrayPointer(w), N_VGetLength(x));
}

static realtype nv_wrmsnorm(N_Vector x, N_Vector w) {
  return sqrt(nv_wsqrsum(x, w) / (double)N_VGetLength(x));
}

/* CVODE's messages are kept for ours, not printed. */
static void cv_error(int code, const char *module, const char *function, char *msg,
                     void *ud) {
  rl_bdf *b = ud;
  snprintf(b->msg, sizeof b->msg, "%s", msg);
}

/* M36: the error weights, 1 / (rtol scale + atol) with the natural scale
   of each entry: ds for a position (not |X|, which depends on where the
   origin is), 1 for a quaternion component. */
static int weights(N_Vector yv, N_Vector wv, void *ud) {
  rl_bdf *b = ud;
  const rl_sim *sim = b->sim;
  double *w = N_VGetArrayPointer(wv);
  for (size_t i = 0; i < sim->nrods; i++) {
    double wx = 1 / (sim->p.rtol * rl_rod_ds(sim->rods[i]) + sim->p.atol);
    double wq = 1 / (sim->p.rtol + sim->p.atol);
    double *wi = w + 7 * sim->offset[i];
    for (size_t k = 0; k < 7 * rl_rod_n(sim->rods[i]); k++) wi[k] = k % 7 < 3 ? wx : wq;
  }
  return 0;
}

/* The rods from a state vector (M36): positions, frames of the normalised
   quaternions. */
static void load(rl_sim *sim, const double *y) {
  for (size_t i = 0; i < sim->nrods; i++) {
    const double *yi = y + 7 * sim->offset[i];
    double *x = rl_rod_positions_mut(sim->rods[i]), *d = rl_rod_frames_mut(sim->rods[i]);
    for (size_t k = 0; k < rl_rod_n(sim->rods[i]); k++) {
      memcpy(x + 3 * k, yi + 7 * k, 3 * sizeof(double));
      rl_quat_frame(yi + 7 * k + 3, d + 9 * k);
    }
  }
}

/* The state vector of the rods. */
static void store(const rl_sim *sim, double *y) {
  for (size_t i = 0; i < sim->nrods; i++) {
    double *yi = y + 7 * sim->offset[i];
    const double *x = rl_rod_positions(sim->rods[i]), *d = rl_rod_frames(sim->rods[i]);
    for (size_t k = 0; k < rl_rod_n(sim->rods[i]); k++) {
      memcpy(yi + 7 * k, x + 3 * k, 3 * sizeof(double));
      rl_frame_quat(d + 9 * k, yi + 7 * k + 3);
    }
  }
}

/* M36: X' = u, q' = 1/2 (0, w) q (quaternion product), for u and w given
   per node; returns 0, or 1 (recoverable: CVODE retries a smaller step) if
   the derivative is not finite. */
static int derivative(size_t nodes, const double *y, const double *u, const double *w,
                      double *f) {
  for (size_t j = 0; j < nodes; j++) {
    const double *q = y + 7 * j + 3, *wj = w + 3 * j;
    double *fj = f + 7 * j, c[3];
    memcpy(fj, u + 3 * j, 3 * sizeof(double));
    rl_cross3(wj, q + 1, c);
    fj[3] = -0.5 * rl_dot3(wj, q + 1);
    for (int k = 0; k < 3; k++) fj[4 + k] = 0.5 * (q[0] * wj[k] + c[k]);
    for (int k = 0; k < 7; k++)
      if (!isfinite(fj[k])) return 1;
  }
  return 0;
}

static int rhs(realtype t, N_Vector yv, N_Vector fv, void *ud) {
  rl_bdf *b = ud;
  rl_sim *sim = b->sim;
  const double *y = N_VGetArrayPointer(yv);
  load(sim, y);
  if (rl_sim_eval(sim, t, &b->cb_err)) {
    b->cb_failed = 1;
    return -1;
  }
  return derivative(sim->nodes, y, sim->u, sim->w, N_VGetArrayPointer(fv));
}

/* M37: the local model of the preconditioner, the right-hand side with
   each node's own mobility only (the self terms of M18). */
static int local_model(sunindextype n, realtype t, N_Vector yv, N_Vector fv, void *ud) {
  rl_bdf *b = ud;
  rl_sim *sim = b->sim;
  const double *y = N_VGetArrayPointer(yv);
  load(sim, y);
  if (rl_sim_eval_forces(sim, t, &b->cb_err)) {
    b->cb_failed = 1;
    return -1;
  }
  const double mu = sim->p.mu, eps = sim->p.eps;
  const double mob = rl_stokes_self_mobility(mu, eps);
  const double rmob = rl_stokes_self_rotational_mobility(mu, eps);
  for (size_t j = 0; j < 3 * sim->nodes; j++) { /* sim->u, w: scratch, the flow is recomputed */
    sim->u[j] = mob * sim->g[j];
    sim->w[j] = rmob * sim->m[j];
  }
  sim->flow_valid = 0;
  return derivative(sim->nodes, y, sim->u, sim->w, N_VGetArrayPointer(fv));
}

/* The local model couples a node to its neighbours only: 7 + 6 entries of
   the state on either side. */
#define LOCAL_BAND 13

/* M37: each tethered node's stiffness S times its own mobility 1/(4 pi mu
   eps), the rate of its stiffest mode; the tethers are fixed for a solver
   run (a change restarts it). */
static int tether_setup(realtype t, N_Vector y, N_Vector fy, booleantype jok,
                        booleantype *jcur, realtype gamma, void *ud) {
  rl_bdf *b = ud;
  const rl_sim *sim = b->sim;
  const double mob = rl_stokes_self_mobility(sim->p.mu, sim->p.eps);
  memset(b->stiff, 0, sim->nodes * sizeof *b->stiff);
  for (size_t i = 0; i < sim->nrods; i++)
    for (size_t k = 0; k < rl_rod_ntethers(sim->rods[i]); k++) {
      const rl_tether *th = rl_rod_tether(sim->rods[i], k);
      b->stiff[sim->offset[i] + th->node] += th->stiffness * mob;
    }
  if (!jok) b->setups++;
  *jcur = SUNTRUE;
  return 0;
}

/* z = P^-1 r, P = I - gamma J_tether: a tethered node's position entries
   divided by 1 + gamma S/(4 pi mu eps), every other entry as it is. */
static int tether_solve(realtype t, N_Vector y, N_Vector fy, N_Vector r, N_Vector z,
                        realtype gamma, realtype delta, int lr, void *ud) {
  rl_bdf *b = ud;
  const double *rv = N_VGetArrayPointer(r);
  double *zv = N_VGetArrayPointer(z);
  memcpy(zv, rv, 7 * b->sim->nodes * sizeof(double));
  for (size_t j = 0; j < b->sim->nodes; j++)
    if (b->stiff[j] > 0)
      for (int c = 0; c < 3; c++) zv[7 * j + c] = rv[7 * j + c] / (1 + gamma * b->stiff[j]);
  return 0;
}

/* M38: the energy root, E_total(t, y) - E. */
static int energy_root(realtype t, N_Vector yv, realtype *g, void *ud) {
  rl_bdf *b = ud;
  rl_sim *sim = b->sim;
  load(sim, N_VGetArrayPointer(yv));
  if (rl_sim_eval_forces(sim, t, &b->cb_err)) {
    b->cb_failed = 1;
    return -1;
  }
  double e = 0;
  for (size_t i = 0; i < sim->nrods; i++) e += sim->energy[i].total;
  g[0] = e - sim->e_root;
  return 0;
}

static int cv_failed(rl_bdf *b, int flag, const char *what, rl_err *err) {
  return rl_err_set(err, RL_ENOMEM, "bdf: %s failed (CVODE flag %d%s%s)", what, flag,
                    b->msg[0] ? ": " : "", b->msg);
}

rl_bdf *rl_bdf_new(rl_sim *sim, rl_err *err) {
  rl_bdf *b = calloc(1, sizeof *b);
  if (!b) {
    rl_err_set(err, RL_ENOMEM, "no memory for the bdf integrator");
    return NULL;
  }
  b->sim = sim;
  b->restart = 1;
  const sunindextype n = (sunindextype)(7 * sim->nodes);
  int flag;
  if (!(b->stiff = calloc(sim->nodes, sizeof *b->stiff)) ||
      (flag = SUNContext_Create(NULL, &b->ctx)) || !(b->cv = CVodeCreate(CV_BDF, b->ctx)) ||
      !(b->y = N_VNew_Serial(n, b->ctx))) {
    rl_err_set(err, RL_ENOMEM, "no memory for the bdf integrator of %zu nodes", sim->nodes);
    rl_bdf_free(b);
    return NULL;
  }
  CVodeSetErrHandlerFn(b->cv, cv_error, b);
  b->y->ops->nvdotprod = b->y->ops->nvdotprodlocal = nv_dot; /* clones copy the ops */
  b->y->ops->nvwsqrsumlocal = nv_wsqrsum;
  b->y->ops->nvwrmsnorm = nv_wrmsnorm;
  if (!(b->yout = N_VClone(b->y))) {
    rl_err_set(err, RL_ENOMEM, "no memory for the bdf integrator of %zu nodes", sim->nodes);
    rl_bdf_free(b);
    return NULL;
  }
  store(sim, N_VGetArrayPointer(b->y));
  const rl_sim_params *p = &sim->p;
  if ((flag = CVodeInit(b->cv, rhs, sim->t, b->y)) ||
      (flag = CVodeWFtolerances(b->cv, weights)) ||
      (flag = CVodeSetUserData(b->cv, b)) || (flag = CVodeSetMaxNumSteps(b->cv, 100000)) ||
      (flag = CVodeSetMaxOrd(b->cv, p->max_order)) ||
      (p->dt_max > 0 && (flag = CVodeSetMaxStep(b->cv, p->dt_max))) ||
      (p->dt_init > 0 && (flag = CVodeSetInitStep(b->cv, p->dt_init)))) {
    cv_failed(b, flag, "setting up CVODE", err);
    rl_bdf_free(b);
    return NULL;
  }
  if (p->linsol == RL_LINSOL_DENSE) {
    b->A = SUNDenseMatrix(n, n, b->ctx);
    b->ls = b->A ? SUNLinSol_Dense(b->y, b->A, b->ctx) : NULL;
    flag = b->ls ? CVodeSetLinearSolver(b->cv, b->ls, b->A) : -1;
  } else if (p->linsol == RL_LINSOL_LOCAL) {
    b->ls = SUNLinSol_SPGMR(b->y, SUN_PREC_LEFT, 0, b->ctx);
    flag = b->ls ? CVodeSetLinearSolver(b->cv, b->ls, NULL) : -1;
    if (!flag) flag = CVBBDPrecInit(b->cv, n, LOCAL_BAND, LOCAL_BAND, LOCAL_BAND, LOCAL_BAND,
                                    0.0, local_model, NULL);
  } else {
    /* Krylov spaces of 10: with CVODE's default of 5 the tethered waves'
       Newton iterations failed often (Sim 14: 87 retried steps in 3 periods,
       8 with 10; docs/PERFORMANCE.md) */
    b->ls = SUNLinSol_SPGMR(b->y, SUN_PREC_RIGHT, 10, b->ctx);
    flag = b->ls ? CVodeSetLinearSolver(b->cv, b->ls, NULL) : -1;
    if (!flag) flag = CVodeSetPreconditioner(b->cv, tether_setup, tether_solve);
  }
  if (flag) {
    cv_failed(b, flag, "setting up the linear solver", err);
    rl_bdf_free(b);
    return NULL;
  }
  b->started = 1;
  return b;
}

void rl_bdf_free(rl_bdf *b) {
  if (!b) return;
  CVodeFree(&b->cv);
  SUNLinSolFree(b->ls);
  SUNMatDestroy(b->A);
  N_VDestroy(b->y);
  N_VDestroy(b->yout);
  SUNContext_Free(&b->ctx);
  free(b->stiff);
  free(b);
}

/* The counters of the current solver run. */
static void run_counts(const rl_bdf *b, long *jac, long *lin, long *rej, long *loc) {
  long etf = 0, ncf = 0;
  *jac = *lin = *loc = 0;
  switch (b->sim->p.linsol) {
  case RL_LINSOL_DENSE:
    CVodeGetNumJacEvals(b->cv, jac);
    break;
  case RL_LINSOL_LOCAL:
    CVodeGetNumPrecEvals(b->cv, jac);
    CVodeGetNumLinIters(b->cv, lin);
    CVBBDPrecGetNumGfnEvals(b->cv, loc);
    break;
  case RL_LINSOL_GMRES:
    *jac = b->setups;
    CVodeGetNumLinIters(b->cv, lin);
    break;
  }
  CVodeGetNumErrTestFails(b->cv, &etf);
  CVodeGetNumNonlinSolvConvFails(b->cv, &ncf);
  *rej = etf + ncf;
}

void rl_bdf_stats(const rl_sim *sim, rl_sim_stats *st) {
  const rl_bdf *b = sim->bdf;
  long jac, lin, rej, loc;
  run_counts(b, &jac, &lin, &rej, &loc);
  st->jacobians = b->jac + jac;
  st->linear_iterations = b->lin + lin;
  st->rejected = b->rej + rej;
  st->local_evaluations = b->loc + loc;
}

/* A new trajectory from the rods as they are, at sim->t (CVODE restarts at
   order 1). */
static int restart(rl_sim *sim, rl_err *err) {
  rl_bdf *b = sim->bdf;
  long jac, lin, rej, loc;
  run_counts(b, &jac, &lin, &rej, &loc);
  b->jac += jac, b->lin += lin, b->rej += rej, b->loc += loc;
  b->setups = 0;
  store(sim, N_VGetArrayPointer(b->y));
  int flag = CVodeReInit(b->cv, sim->t, b->y);
  if (!flag && sim->p.linsol == RL_LINSOL_LOCAL)
    flag = CVBBDPrecReInit(b->cv, LOCAL_BAND, LOCAL_BAND, 0.0);
  if (flag) return cv_failed(b, flag, "restarting CVODE", err);
  b->root_on = -1; /* set again below */
  b->restart = b->showing = 0;
  b->t_prev = b->t_n = sim->t;
  return RL_OK;
}

/* The stop time and the energy root, as the sim has them now. */
static int settings(rl_sim *sim, rl_err *err) {
  rl_bdf *b = sim->bdf;
  int flag = 0;
  if (b->root_on != sim->root_on || (sim->root_on && b->e_root != sim->e_root)) {
    int down = -1; /* only crossings from above */
    flag = CVodeRootInit(b->cv, sim->root_on ? 1 : 0, energy_root);
    if (!flag && sim->root_on) flag = CVodeSetRootDirection(b->cv, &down);
    if (!flag && sim->root_on) flag = CVodeSetNoInactiveRootWarn(b->cv);
    b->root_on = sim->root_on;
    b->e_root = sim->e_root;
  }
  if (!flag)
    flag = CVodeSetStopTime(b->cv, isnan(sim->t_stop) || sim->t_stop <= b->t_n ? HUGE_VAL
                                                                                 : sim->t_stop);
  return flag ? cv_failed(b, flag, "setting the stop time or the energy root", err) : RL_OK;
}

/* Back to the solver's own state after a failure or a shown state. */
static void resume(rl_sim *sim) {
  rl_bdf *b = sim->bdf;
  load(sim, N_VGetArrayPointer(b->y));
  sim->t = b->t_n;
  b->showing = 0;
  rl_sim_mark_stepped(sim);
}

int rl_bdf_step(rl_sim *sim, long nsteps, rl_err *err) {
  rl_bdf *b = sim->bdf;
  int rc;
  if (b->restart || rl_sim_changed_outside(sim)) {
    if ((rc = restart(sim, err))) return rc;
  } else if (b->showing) {
    resume(sim);
  }
  if ((rc = settings(sim, err))) return rc;
  for (long s = 0; s < nsteps; s++) {
    if ((rc = rl_sim_check_interrupt(sim, err))) return rc;
    /* the work of loads and motors (M43), by the trapezoid rule over the step */
    const int outside = rl_sim_has_outside(sim);
    const double t0 = sim->t;
    double p0[2] = {0, 0};
    if (outside) {
      if ((rc = rl_sim_eval(sim, t0, err))) return rc;
      p0[0] = sim->work.load_power;
      p0[1] = sim->work.motor_power;
    }
    long before = 0, after = 0;
    CVodeGetNumSteps(b->cv, &before);
    double tout = isnan(sim->t_stop) || sim->t_stop <= b->t_n ? b->t_n + 1 : sim->t_stop;
    realtype tret = b->t_n, tcur = b->t_n;
    b->cb_failed = 0;
    b->msg[0] = 0;
    int flag = CVode(b->cv, tout, b->yout, &tret, CV_ONE_STEP);
    CVodeGetNumSteps(b->cv, &after);
    if (flag < 0) {
      resume(sim);
      if (b->cb_failed) {
        if (err) *err = b->cb_err;
        return b->cb_err.code;
      }
      char what[700];
      snprintf(what, sizeof what, "the BDF solver failed (CVODE flag %d: %s)", flag, b->msg);
      return rl_sim_unstable(sim, 0, what, err);
    }
    CVodeGetCurrentTime(b->cv, &tcur);
    if (after > before) b->t_prev = b->t_n;
    b->t_n = tcur;
    CVodeGetDky(b->cv, tcur, 0, b->y);
    load(sim, N_VGetArrayPointer(b->yout));
    sim->t = tret;
    b->showing = tret != tcur;
    rl_sim_mark_stepped(sim);
    sim->steps += after - before;
    sim->stats.steps += after - before;
    sim->at_root = flag == CV_ROOT_RETURN;
    if ((rc = rl_sim_check_state(sim, 0, err))) {
      resume(sim);
      return rc;
    }
    if (outside) {
      if ((rc = rl_sim_eval(sim, sim->t, err))) return rc;
      sim->work.load_work += 0.5 * (p0[0] + sim->work.load_power) * (sim->t - t0);
      sim->work.motor_work += 0.5 * (p0[1] + sim->work.motor_power) * (sim->t - t0);
    }
    if (sim->at_root || flag == CV_TSTOP_RETURN) break;
  }
  return RL_OK;
}

int rl_bdf_show(rl_sim *sim, double t, rl_err *err) {
  rl_bdf *b = sim->bdf;
  if (b->restart || rl_sim_changed_outside(sim)) {
    if (t == sim->t) return RL_OK;
    return rl_err_set(err, RL_EINVAL, "the rods changed since the last step: only their "
                      "current state (t = %.9g s) can be shown", sim->t);
  }
  if (!(t >= b->t_prev && t <= b->t_n))
    return rl_err_set(err, RL_EINVAL, "t = %.9g s is outside the last step [%.9g, %.9g] s",
                      t, b->t_prev, b->t_n);
  if (t == b->t_n) {
    resume(sim);
    return RL_OK;
  }
  int flag = CVodeGetDky(b->cv, t, 0, b->yout);
  if (flag) return cv_failed(b, flag, "interpolating", err);
  load(sim, N_VGetArrayPointer(b->yout));
  sim->t = t;
  b->showing = 1;
  rl_sim_mark_stepped(sim);
  return RL_OK;
}

void rl_bdf_span(const rl_sim *sim, double *t0, double *t1) {
  const rl_bdf *b = sim->bdf;
  if (b->restart || rl_sim_changed_outside(sim)) {
    *t0 = *t1 = sim->t;
    return;
  }
  *t0 = b->t_prev;
  *t1 = b->t_n;
}
