/*
** Forward Euler for X and Rodrigues rotation of the frames (docs/model.md
** M19-M20), the thesis' scheme, with the blow-up checks of M34.
*/
#include <math.h>
#include <string.h>

#include "step/sim_impl.h"
#include "util/vec3.h"

/* Forward Euler and Rodrigues for the nodes of one chunk (flat numbering). */
static void update_chunk(void *ctx, size_t task) {
  rl_sim *sim = ctx;
  const double dt = sim->p.dt;
  size_t a = task * sim->chunk, b = a + sim->chunk < sim->nodes ? a + sim->chunk : sim->nodes;
  size_t i = 0;
  for (size_t j = a; j < b; j++) {
    while (i + 1 < sim->nrods && sim->offset[i + 1] <= j) i++;
    size_t k = j - sim->offset[i];
    double *x = sim->xs[i] + 3 * k;
    for (int c = 0; c < 3; c++) x[c] += dt * sim->u[3 * j + c]; /* M19 */
    rl_frame_rotate(sim->ds[i] + 9 * k, sim->w + 3 * j, dt);     /* M20 */
  }
}

/* Whether v reversed against the step before and grew: v . p < -|p|^2,
   the signature of a mode with dt*rate > 2 (M34). Not for motions below
   floor (round-off of a rod at rest). */
static int reversed(const double *v, const double *p, size_t n3, double floor) {
  double vp = 0, pp = 0, vv = 0;
  for (size_t j = 0; j < n3; j++) {
    vp += v[j] * p[j];
    pp += p[j] * p[j];
    vv += v[j] * v[j];
  }
  return vp < -pp && vv > floor * floor;
}

/* The velocities of this step against the last one's: RL_EUNSTABLE after
   10 steps in a row whose velocity reversed and grew. */
static int check_reversal(rl_sim *sim, rl_err *err) {
  const size_t n3 = 3 * sim->nodes;
  const double dt = sim->p.dt;
  double ds = INFINITY;
  for (size_t i = 0; i < sim->nrods; i++) ds = fmin(ds, rl_rod_ds(sim->rods[i]));
  if (sim->have_prev) {
    int ru = reversed(sim->u, sim->u_prev, n3, 1e-6 * ds / dt);
    int rw = reversed(sim->w, sim->w_prev, n3, 1e-6 / dt);
    sim->reversals = ru || rw ? sim->reversals + 1 : 0;
    if (sim->reversals >= 10)
      return rl_sim_unstable(sim, dt, ru
                                          ? "the velocities reverse and grow at every step"
                                          : "the angular velocities reverse and grow at every step",
                             err);
  }
  memcpy(sim->u_prev, sim->u, n3 * sizeof(double));
  memcpy(sim->w_prev, sim->w, n3 * sizeof(double));
  sim->have_prev = 1;
  return RL_OK;
}

int rl_euler_step(rl_sim *sim, long nsteps, rl_err *err) {
  const double dt = sim->p.dt;
  for (long s = 0; s < nsteps; s++) {
    int rc = rl_sim_check_interrupt(sim, err);
    if (rc || (rc = rl_sim_eval(sim, sim->t, err)) || (rc = rl_sim_check_state(sim, dt, err)) || (rc = check_reversal(sim, err)))
      return rc;
    for (size_t i = 0; i < sim->nrods; i++) {
      sim->xs[i] = rl_rod_positions_mut(sim->rods[i]);
      sim->ds[i] = rl_rod_frames_mut(sim->rods[i]);
    }
    sim->work.load_work += dt * sim->work.load_power; /* the powers of state n, as M19 */
    sim->work.motor_work += dt * sim->work.motor_power;
    rc = rl_pool_run(sim->pool, (sim->nodes + sim->chunk - 1) / sim->chunk, update_chunk, sim,
                     err);
    if (rc) return rc;
    rl_sim_mark_stepped(sim);
    sim->steps++;
    sim->stats.steps++;
    sim->t = (double)sim->steps * dt;
  }
  return RL_OK;
}
