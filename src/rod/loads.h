/*
** What acts on a rod from outside (docs/model.md M39-M43): external point
** forces and torques on its nodes, and clamps that hold a node's position
** and frame, optionally turned by a motor at a set rate or with a set
** torque. One rl_loads per rod; a sim is told of it (rl_sim_set_loads) and
** applies it at every evaluation. Nodes are 0-based here.
*/
#ifndef RL_LOADS_H
#define RL_LOADS_H

#include <stddef.h>

#include "rod/rod.h"
#include "util/err.h"

typedef struct rl_loads rl_loads;

/* A load on every node rather than one. */
#define RL_EVERY_NODE ((size_t)-1)

typedef enum rl_load_kind { RL_LOAD_FORCE, RL_LOAD_TORQUE } rl_load_kind;

/*
** A user load at the n nodes (positions x, n xyz triples) at time t, into
** out (n xyz triples, zeroed before the call). Returns RL_OK, or
** RL_ECALLBACK with a message in err.
*/
typedef int (*rl_load_fn)(void *ctx, size_t n, const double *x, double t, double *out,
                          rl_err *err);

/* A motor's rate or torque at time t, into *value. */
typedef int (*rl_motor_fn)(void *ctx, double t, double *value, rl_err *err);

typedef struct rl_load {
  rl_load_kind kind;
  size_t node;      /* or RL_EVERY_NODE */
  double value[3];  /* when fn is NULL */
  rl_load_fn fn;    /* or NULL */
  void *ctx;
} rl_load;

typedef enum rl_motor_kind {
  RL_MOTOR_NONE,   /* the frame is held */
  RL_MOTOR_RATE,   /* the frame turns about axis at a set rate (rad/s) */
  RL_MOTOR_TORQUE  /* a set torque about axis; free to spin about it, all else held */
} rl_motor_kind;

typedef struct rl_clamp {
  size_t node;
  double position[3]; /* held */
  double frame[9];    /* D1, D2, D3 when clamped (the frame the motor turns) */
  rl_motor_kind motor;
  double axis[3];     /* unit vector (normalised by rl_loads_clamp) */
  double value;       /* rate or torque when fn is NULL */
  rl_motor_fn fn;     /* or NULL */
  void *ctx;
} rl_clamp;

/* The loads of rod (borrowed: it must outlive them). NULL when out of memory. */
rl_loads *rl_loads_new(rl_rod *rod, rl_err *err);
void rl_loads_free(rl_loads *l);
rl_rod *rl_loads_rod(const rl_loads *l);
/* Grows at every change: whoever caches what the loads give compares it. */
unsigned long rl_loads_version(const rl_loads *l);

/* A constant load (fn NULL) or a user function; node < n or RL_EVERY_NODE. */
int rl_loads_add(rl_loads *l, const rl_load *load, rl_err *err);
size_t rl_loads_count(const rl_loads *l);
const rl_load *rl_loads_get(const rl_loads *l, size_t i);

/*
** Add the loads at time t to g (forces) and m (torques), n xyz triples each,
** and write the external loads alone into ext (6 doubles per node: force,
** torque), for their power. Returns RL_OK or RL_ECALLBACK.
*/
int rl_loads_apply(rl_loads *l, double t, double *g, double *m, double *ext, rl_err *err);

/* A clamp of node with the node's current position and frame, no motor. */
void rl_clamp_init(rl_clamp *c, const rl_rod *rod, size_t node);
/*
** Clamp c->node (one clamp per node): moves the node to c->position and
** c->frame (orthonormal, right-handed to 1e-8) and holds them from now on.
** A motor needs a non-zero axis and a finite value.
*/
int rl_loads_clamp(rl_loads *l, const rl_clamp *c, rl_err *err);
size_t rl_loads_nclamps(const rl_loads *l);
const rl_clamp *rl_loads_clamp_get(const rl_loads *l, size_t i);
/*
** While the loads are held (a sim evaluating them, when a load or motor
** function may run), rl_loads_add and rl_loads_clamp refuse with a message:
** they would move the arrays the evaluation is reading. Holds nest.
*/
void rl_loads_hold(rl_loads *l);
void rl_loads_release(rl_loads *l);

/* The motor's rate or torque at time t (0 without a motor). */
int rl_clamp_motor_value(const rl_clamp *c, double t, double *value, rl_err *err);

#endif
