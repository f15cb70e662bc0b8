/*
** Unit systems (util/units.h; docs/PHYSICS.md, "Units").
*/
#include "util/units.h"

#include <math.h>
#include <string.h>

/* Exponents of mass, length and time of each quantity, and its label in
   each system. */
static const struct {
  const char *name;
  int M, L, T;
  const char *label[RL_UNITS_COUNT];
} quantities[RL_Q_COUNT] = {
  [RL_Q_LENGTH] = {"length", 0, 1, 0, {"um", "um"}},
  [RL_Q_TIME] = {"time", 0, 0, 1, {"s", "s"}},
  [RL_Q_VELOCITY] = {"velocity", 0, 1, -1, {"um/s", "um/s"}},
  [RL_Q_ANGULAR_VELOCITY] = {"angular_velocity", 0, 0, -1, {"rad/s", "rad/s"}},
  [RL_Q_CURVATURE] = {"curvature", 0, -1, 0, {"um^-1", "um^-1"}},
  [RL_Q_VISCOSITY] = {"viscosity", 1, -1, -1, {"dag um^-1 s^-1", "pN s um^-2"}},
  [RL_Q_FORCE] = {"force", 1, 1, -2, {"dag um s^-2", "pN"}},
  [RL_Q_TORQUE] = {"torque", 1, 2, -2, {"dag um^2 s^-2", "pN um"}},
  [RL_Q_ENERGY] = {"energy", 1, 2, -2, {"dag um^2 s^-2", "pN um"}},
  [RL_Q_POWER] = {"power", 1, 2, -3, {"dag um^2 s^-3", "pN um/s"}},
  [RL_Q_BENDING_MODULUS] = {"bending_modulus", 1, 3, -2, {"dag um^3 s^-2", "pN um^2"}},
  [RL_Q_STIFFNESS] = {"stiffness", 1, 0, -2, {"dag s^-2", "pN um^-1"}},
  [RL_Q_ONE] = {"one", 0, 0, 0, {"1", "1"}},
};

static const struct {
  const char *description;
  double kg; /* the mass unit; the length unit is 1 um, the time unit 1 s */
} systems[RL_UNITS_COUNT] = {
  [RL_UNITS_THESIS] = {"decagram, um, s (the thesis' tables): force dag um s^-2 = 10 nN, "
                       "energy dag um^2 s^-2 = 10 fJ (the thesis labels it fJ), viscosity "
                       "dag um^-1 s^-1 = 1e4 Pa s (water 8.9e-8), a in dag um^3 s^-2 = "
                       "1e4 pN um^2",
                       1e-2},
  [RL_UNITS_PN] = {"pN, um, s: energy pN um = 1e-18 J, viscosity pN s um^-2 = Pa s "
                   "(water 8.9e-4), a in pN um^2, b in pN, tether stiffness in pN/um",
                   1e-6},
};

const char *const rl_units_names[] = {"thesis", "pN-um-s", NULL};

const char *rl_units_name(rl_units u) { return rl_units_names[u]; }
const char *rl_units_description(rl_units u) { return systems[u].description; }

int rl_units_lookup(const char *name, rl_units *u, rl_err *err) {
  for (int i = 0; i < RL_UNITS_COUNT; i++)
    if (strcmp(name, rl_units_names[i]) == 0) {
      *u = (rl_units)i;
      return RL_OK;
    }
  return rl_err_set(err, RL_EINVAL, "'units' must be \"thesis\" or \"pN-um-s\", got '%s'",
                    name);
}

const char *rl_quantity_name(rl_quantity q) { return quantities[q].name; }

int rl_quantity_lookup(const char *name, rl_quantity *q, rl_err *err) {
  for (int i = 0; i < RL_Q_COUNT; i++)
    if (strcmp(name, quantities[i].name) == 0) {
      *q = (rl_quantity)i;
      return RL_OK;
    }
  char known[400] = "";
  for (int i = 0; i < RL_Q_COUNT; i++) {
    if (i) strcat(known, ", ");
    strcat(known, quantities[i].name);
  }
  return rl_err_set(err, RL_EINVAL, "unknown quantity '%s'; known: %s", name, known);
}

const char *rl_units_label(rl_units u, rl_quantity q) { return quantities[q].label[u]; }

double rl_units_si(rl_units u, rl_quantity q) {
  return pow(systems[u].kg, quantities[q].M) * pow(1e-6, quantities[q].L);
}

double rl_units_convert(double x, rl_quantity q, rl_units from, rl_units to) {
  return x * pow(systems[from].kg / systems[to].kg, quantities[q].M);
}

double rl_units_water(rl_units u) { return 8.9e-4 / rl_units_si(u, RL_Q_VISCOSITY); }
