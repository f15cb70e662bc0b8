/*
** External loads and clamps of a rod (docs/model.md M39, M40).
*/
#include "rod/loads.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "util/vec3.h"

struct rl_loads {
  rl_rod *rod;
  rl_load *loads;
  size_t nloads;
  rl_clamp *clamps;
  size_t nclamps;
  double *scratch; /* n xyz: one user function's output */
  unsigned long version;
  int held;        /* evaluations under way (rl_loads_hold) */
};

rl_loads *rl_loads_new(rl_rod *rod, rl_err *err) {
  rl_loads *l = calloc(1, sizeof *l);
  if (!l) {
    rl_err_set(err, RL_ENOMEM, "no memory for the loads of a rod");
    return NULL;
  }
  l->rod = rod;
  return l;
}

void rl_loads_free(rl_loads *l) {
  if (!l) return;
  free(l->loads);
  free(l->clamps);
  free(l->scratch);
  free(l);
}

rl_rod *rl_loads_rod(const rl_loads *l) { return l->rod; }
unsigned long rl_loads_version(const rl_loads *l) { return l->version; }
size_t rl_loads_count(const rl_loads *l) { return l->nloads; }
const rl_load *rl_loads_get(const rl_loads *l, size_t i) {
  return i < l->nloads ? &l->loads[i] : NULL;
}
size_t rl_loads_nclamps(const rl_loads *l) { return l->nclamps; }
const rl_clamp *rl_loads_clamp_get(const rl_loads *l, size_t i) {
  return i < l->nclamps ? &l->clamps[i] : NULL;
}

void rl_loads_hold(rl_loads *l) { l->held++; }
void rl_loads_release(rl_loads *l) { l->held--; }

/* RL_EINVAL while held: what would change the loads inside their own evaluation. */
static int check_not_held(const rl_loads *l, const char *what, rl_err *err) {
  if (!l->held) return RL_OK;
  return rl_err_set(err, RL_EINVAL, "cannot %s while the rod's loads are being evaluated "
                    "(inside a load, motor or Omega function)", what);
}

static int finite3(const double *v) { return isfinite(v[0]) && isfinite(v[1]) && isfinite(v[2]); }

int rl_loads_add(rl_loads *l, const rl_load *load, rl_err *err) {
  size_t n = rl_rod_n(l->rod);
  int rc = check_not_held(l, "add a load", err);
  if (rc) return rc;
  if (load->node != RL_EVERY_NODE && load->node >= n)
    return rl_err_set(err, RL_EINVAL, "'node' must be in 1..%zu, got %zu", n, load->node + 1);
  if (!load->fn && !finite3(load->value))
    return rl_err_set(err, RL_EINVAL, "the %s must be finite, got (%g, %g, %g)",
                      load->kind == RL_LOAD_FORCE ? "force" : "torque", load->value[0],
                      load->value[1], load->value[2]);
  if (load->fn && !l->scratch && !(l->scratch = malloc(3 * n * sizeof *l->scratch)))
    return rl_err_set(err, RL_ENOMEM, "no memory for a load function");
  rl_load *a = realloc(l->loads, (l->nloads + 1) * sizeof *a);
  if (!a) return rl_err_set(err, RL_ENOMEM, "no memory for a load");
  l->loads = a;
  a[l->nloads++] = *load;
  l->version++;
  return RL_OK;
}

/* M39: g_k += F_k, m_k += T_k; ext keeps them apart for their power. */
int rl_loads_apply(rl_loads *l, double t, double *g, double *m, double *ext, rl_err *err) {
  const size_t n = rl_rod_n(l->rod);
  const double *x = rl_rod_positions(l->rod);
  memset(ext, 0, 6 * n * sizeof *ext);
  for (size_t i = 0; i < l->nloads; i++) {
    const rl_load *ld = &l->loads[i];
    double *dst = ld->kind == RL_LOAD_FORCE ? g : m;
    size_t a = ld->node == RL_EVERY_NODE ? 0 : ld->node;
    size_t b = ld->node == RL_EVERY_NODE ? n : ld->node + 1;
    const double *v = NULL;
    if (ld->fn) {
      memset(l->scratch, 0, 3 * n * sizeof *l->scratch);
      if (ld->fn(ld->ctx, n, x, t, l->scratch, err)) return RL_ECALLBACK;
    } else {
      v = ld->value;
    }
    for (size_t k = a; k < b; k++) {
      const double *f = v ? v : l->scratch + 3 * k;
      double *e = ext + 6 * k + (ld->kind == RL_LOAD_FORCE ? 0 : 3);
      for (int c = 0; c < 3; c++) {
        dst[3 * k + c] += f[c];
        e[c] += f[c];
      }
    }
  }
  return RL_OK;
}

void rl_clamp_init(rl_clamp *c, const rl_rod *rod, size_t node) {
  memset(c, 0, sizeof *c);
  c->node = node;
  c->motor = RL_MOTOR_NONE;
  if (node < rl_rod_n(rod)) {
    memcpy(c->position, rl_rod_positions(rod) + 3 * node, sizeof c->position);
    memcpy(c->frame, rl_rod_frames(rod) + 9 * node, sizeof c->frame);
  }
}

/* Orthonormal and right-handed to 1e-8, as rl_rod_new_points asks. */
static int frame_ok(const double *d) {
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 3; j++)
      if (!(fabs(rl_dot3(d + 3 * i, d + 3 * j) - (i == j)) <= 1e-8)) return 0;
  double c[3];
  rl_cross3(d, d + 3, c);
  return rl_dot3(c, d + 6) > 0;
}

int rl_loads_clamp(rl_loads *l, const rl_clamp *c, rl_err *err) {
  size_t n = rl_rod_n(l->rod);
  int rc = check_not_held(l, "clamp a node", err);
  if (rc) return rc;
  if (c->node >= n)
    return rl_err_set(err, RL_EINVAL, "'node' must be in 1..%zu, got %zu", n, c->node + 1);
  for (size_t i = 0; i < l->nclamps; i++)
    if (l->clamps[i].node == c->node)
      return rl_err_set(err, RL_EINVAL, "node %zu is clamped already", c->node + 1);
  if (!finite3(c->position))
    return rl_err_set(err, RL_EINVAL, "'position' must be finite, got (%g, %g, %g)",
                      c->position[0], c->position[1], c->position[2]);
  if (!frame_ok(c->frame))
    return rl_err_set(err, RL_EINVAL,
                      "'frame' must be orthonormal and right-handed (D1 x D2 = D3) to 1e-8");
  rl_clamp k = *c;
  if (k.motor != RL_MOTOR_NONE) {
    double len = sqrt(rl_dot3(k.axis, k.axis));
    if (!(len > 0) || !isfinite(len))
      return rl_err_set(err, RL_EINVAL, "'axis' must be a non-zero finite vector, got (%g, %g, %g)",
                        k.axis[0], k.axis[1], k.axis[2]);
    for (int i = 0; i < 3; i++) k.axis[i] /= len;
    if (!k.fn && !isfinite(k.value))
      return rl_err_set(err, RL_EINVAL, "the motor's %s must be finite, got %g",
                        k.motor == RL_MOTOR_RATE ? "rate" : "torque", k.value);
  }
  rl_clamp *a = realloc(l->clamps, (l->nclamps + 1) * sizeof *a);
  if (!a) return rl_err_set(err, RL_ENOMEM, "no memory for a clamp");
  l->clamps = a;
  a[l->nclamps++] = k;
  memcpy(rl_rod_positions_mut(l->rod) + 3 * k.node, k.position, sizeof k.position);
  memcpy(rl_rod_frames_mut(l->rod) + 9 * k.node, k.frame, sizeof k.frame);
  l->version++;
  return RL_OK;
}

int rl_clamp_motor_value(const rl_clamp *c, double t, double *value, rl_err *err) {
  if (c->motor == RL_MOTOR_NONE) {
    *value = 0;
    return RL_OK;
  }
  if (!c->fn) {
    *value = c->value;
    return RL_OK;
  }
  if (c->fn(c->ctx, t, value, err)) return RL_ECALLBACK;
  if (!isfinite(*value))
    return rl_err_set(err, RL_ECALLBACK, "the motor's %s function returned %g at t = %g s",
                      c->motor == RL_MOTOR_RATE ? "rate" : "torque", *value, t);
  return RL_OK;
}
