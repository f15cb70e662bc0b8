/* The parameter tables (step/params.h): defaults, ranges, methods, names, and
   that rl_sim_new refuses by them. */
#include <math.h>
#include <string.h>

#include "check.h"
#include "step/params.h"

static int has(const rl_err *e, const char *s) { return strstr(e->msg, s) != NULL; }

int main(void) {
  const rl_param_set *S = &rl_sim_param_set;
  rl_sim_params p;
  rl_param_defaults(S, &p);
  CHECK(p.method == RL_EULER && p.rtol == 1e-6 && p.max_order == 5 && p.linsol == RL_LINSOL_GMRES &&
        p.torque == RL_TORQUE_THESIS && p.units == RL_UNITS_THESIS, "defaults");
  CHECK(p.mu == 0 && p.dt == 0, "no default viscosity or step");
  rl_err e;
  /* required keys with no default fail the range */
  CHECK(rl_param_check(S, &p, RL_EULER, &e) == RL_EINVAL && has(&e, "'mu' must be a positive viscosity"),
        "%s", e.msg);
  p.mu = 8.9e-8, p.eps = 0.5, p.dt = 1e-7;
  CHECK(rl_param_check(S, &p, RL_EULER, &e) == RL_OK, "%s", e.msg);
  /* a bdf key set under Euler is refused, naming its method */
  p.atol = 1e-9;
  CHECK(rl_param_check(S, &p, RL_EULER, &e) == RL_EINVAL && has(&e, "'atol' = 1e-09 is an option of "
        "method = \"bdf\""), "%s", e.msg);
  p.atol = 0;
  /* and dt under bdf */
  CHECK(rl_param_check(S, &p, RL_BDF, &e) == RL_EINVAL && has(&e, "'dt' = 1e-07 is an option of "
        "method = \"euler\""), "%s", e.msg);
  p.dt = 0;
  CHECK(rl_param_check(S, &p, RL_BDF, &e) == RL_OK, "%s", e.msg);
  /* ranges: open ends, integers, names */
  const rl_param *rtol = rl_param_find(S, "rtol"), *mo = rl_param_find(S, "max_order");
  CHECK(rtol && rl_param_check_value(rtol, 1, &e) == RL_EINVAL && has(&e, "in (0, 1)"), "%s", e.msg);
  CHECK(rl_param_check_value(rtol, 0.5, &e) == RL_OK && rl_param_check_value(rtol, NAN, &e) == RL_EINVAL,
        "rtol 0.5 in, NaN out");
  CHECK(mo && rl_param_check_value(mo, 6, &e) == RL_EINVAL && has(&e, "in 1..5"), "%s", e.msg);
  CHECK(rl_param_check_value(mo, 2.5, &e) == RL_EINVAL, "an integer parameter refuses 2.5");
  CHECK(rl_param_put(mo, &p, 1e12, &e) == RL_EINVAL, "1e12 does not fit an int");
  /* zeros of C callers: the defaults */
  p.rtol = 0, p.max_order = 0;
  rl_param_fill_zeros(S, &p, RL_BDF);
  CHECK(p.rtol == 1e-6 && p.max_order == 5 && p.dt_max == 0, "zeros filled: rtol %g order %d", p.rtol,
        p.max_order);
  /* names, read by one rule */
  int v = -1;
  const rl_param *units = rl_param_find(S, "units");
  CHECK(rl_param_lookup_name(units, "pN-um-s", &v, &e) == RL_OK && v == RL_UNITS_PN, "units by name");
  CHECK(rl_param_lookup_name(units, "SI", &v, &e) == RL_EINVAL && has(&e, "got 'SI'"), "%s", e.msg);
  char buf[64];
  p.method = RL_BDF;
  rl_param_format(rl_param_find(S, "method"), p.method, buf, sizeof buf);
  CHECK(strcmp(buf, "\"bdf\"") == 0, "format %s", buf);
  rl_param_format(rtol, p.rtol, buf, sizeof buf);
  CHECK(strcmp(buf, "9.9999999999999995e-07") == 0, "format %s", buf);
  /* every entry's default is in its range, or a zero meaning none */
  for (size_t i = 0; i < S->n; i++) {
    const rl_param *q = &S->params[i];
    int ok = (q->flags & RL_PF_REQUIRED) || ((q->flags & RL_PF_ZERO_DEFAULT) && q->def == 0) ||
             rl_param_check_value(q, q->def, &e) == RL_OK;
    CHECK(ok, "default of '%s'", q->key);
  }
  /* the sim refuses by the same table, contact included */
  rl_rod *rod = rl_rod_new_straight(5, 0.1, 0, NULL);
  rl_sim_params bad = {8.9e-8, 0.5, 1e-7};
  bad.contact.distance = -1;
  CHECK(!rl_sim_new(&bad, &rod, 1, &e) && has(&e, "contact: 'distance' must be"), "%s", e.msg);
  bad.contact.distance = 0, bad.torque = (rl_torque)7;
  CHECK(!rl_sim_new(&bad, &rod, 1, &e) && has(&e, "'torque' must be"), "%s", e.msg);
  bad.torque = RL_TORQUE_VARIATIONAL, bad.units = RL_UNITS_PN;
  rl_sim *sim = rl_sim_new(&bad, &rod, 1, &e);
  CHECK(sim && rl_sim_torque(sim) == RL_TORQUE_VARIATIONAL && rl_sim_units(sim) == RL_UNITS_PN,
        "torque and units from the parameters");
  rl_sim_free(sim);
  rl_rod_free(rod);
  return check_report("test_params");
}
