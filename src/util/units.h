/*
** Unit systems. The code is unit-free: a unit system only names what the
** numbers are (labels in files, messages and docs) and converts numbers
** between systems (docs/PHYSICS.md, "Units"). Two systems:
**   RL_UNITS_THESIS  decagram, um, s: the thesis' tables (force 10 nN,
**                    energy 10 fJ, water mu = 8.9e-8);
**   RL_UNITS_PN      pN, um, s: energy pN um, viscosity Pa s (water 8.9e-4).
** Length, time and angle units are the same in both: only quantities that
** carry mass differ, by the mass ratio 1 dag / 1 mg = 1e4.
*/
#ifndef RL_UNITS_H
#define RL_UNITS_H

#include "util/err.h"

typedef enum rl_units { RL_UNITS_THESIS, RL_UNITS_PN, RL_UNITS_COUNT } rl_units;

typedef enum rl_quantity {
  RL_Q_LENGTH,           /* X, ds, eps */
  RL_Q_TIME,             /* t, dt */
  RL_Q_VELOCITY,         /* u, sigma */
  RL_Q_ANGULAR_VELOCITY, /* omega */
  RL_Q_CURVATURE,        /* Omega, kappa, tau */
  RL_Q_VISCOSITY,        /* mu */
  RL_Q_FORCE,            /* g, F, b1..b3 */
  RL_Q_TORQUE,           /* m, N */
  RL_Q_ENERGY,           /* E */
  RL_Q_POWER,            /* sum g.u + m.omega, dE/dt */
  RL_Q_BENDING_MODULUS,  /* a1..a3 */
  RL_Q_STIFFNESS,        /* tether S */
  RL_Q_ONE,              /* dimensionless */
  RL_Q_COUNT
} rl_quantity;

/* The systems' names by rl_units, NULL-terminated. */
extern const char *const rl_units_names[];
/* "thesis" or "pN-um-s". */
const char *rl_units_name(rl_units u);
/* One line: the base units and what the derived ones are in SI. */
const char *rl_units_description(rl_units u);
/* By name; RL_EINVAL naming the known systems if name is none of them. */
int rl_units_lookup(const char *name, rl_units *u, rl_err *err);

/* "energy", "bending_modulus", ...; and back (RL_EINVAL if unknown). */
const char *rl_quantity_name(rl_quantity q);
int rl_quantity_lookup(const char *name, rl_quantity *q, rl_err *err);

/* The unit of q in u, as written in files: "dag um^2 s^-2", "pN um", ... */
const char *rl_units_label(rl_units u, rl_quantity q);
/* One unit of q in u, in SI (1e-14 for the thesis' energy: 10 fJ). */
double rl_units_si(rl_units u, rl_quantity q);
/* x (a q in from) in to. */
double rl_units_convert(double x, rl_quantity q, rl_units from, rl_units to);
/* Water's viscosity, 8.9e-4 Pa s, in u. */
double rl_units_water(rl_units u);

#endif
