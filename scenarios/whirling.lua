-- A straight rod clamped at node 1 and turned about its own axis (z) by a
-- motor, at a set rate or with a set torque; the other end free. Below a
-- critical rate it twirls (spins in place, straight and twisted); above it
-- it whirls (bows out and precesses about the axis). Wolgemuth, Powers &
-- Goldstein (PRL 84, 1623, 2000): omega_c = 8.9 A / (zeta_r L^2), here
-- with zeta_r = 2 pi mu eps^2 (docs/whirling.md, docs/model.md M44-M46).
-- Units: the thesis' decagram-um-s system (water mu = 8.9e-8, a = 3.5e-3 is
-- 35 pN um^2, docs/model.md "Units").
-- Parameters (name=value):
--   n = 51 nodes, ds = 0.1 um (L = 5 um; or length = L um), a = 3.5e-3 (bending a1 = a2),
--   c = 3.5e-3 (twist a3), b = 0.8 (shear and stretch), mu = 8.9e-8 (water),
--   eps = 0.5 um, bow = 0.01 um (the start's tip offset, which seeds the
--   instability), t_end = 0.08 s, factor = 1.5: rate = factor * omega_c,
--   or rate = W rad/s, or torque = T (a set-torque motor instead),
--   out = whirling.h5 ("" for none), threshold = 0.05 (the tip distance / L
--   that counts as a whirl, whirling.state).
-- Stepping (docs/whirling.md "Stepping"): method = "euler" (forward Euler,
--   dt = 1e-7 s, a sample every sample = 5000 steps, or every sample_t s)
--   or method = "bdf" (CVODE, rodlab.sim's rtol = 1e-6, atol = 0, dt_max
--   (s; 0 = none), max_order = 5; a sample every sample_t = 5e-4 s).
--   An option of the other method is an error.
--   rodlab run scenarios/whirling.lua factor=0.7
--   rodlab run scenarios/whirling.lua torque=6e-3 t_end=0.1
--   rodlab run scenarios/whirling.lua method=bdf rtol=1e-6 factor=0.7
local whirling = require("rodlab.whirling")

local P = {}
for k, v in pairs { n = 51, length = 0, ds = 0.1, a = 3.5e-3, c = 3.5e-3, b = 0.8, mu = 8.9e-8, eps = 0.5,
                    bow = 0.01, t_end = 0.08, factor = 1.5, rate = 0, torque = 0, out = "whirling.h5",
                    threshold = 0.05 } do
  P[k] = rodlab.arg(k, v)
end
for k, v in pairs(whirling.STEPPING) do P[k] = rodlab.arg(k, v) end
if P.length > 0 then P.n = math.floor(P.length / P.ds + 0.5) + 1 end -- length wins over n
local L = (P.n - 1) * P.ds
local zr = whirling.zeta_r(P.mu, P.eps)
local wc = whirling.critical_rate(P.a, zr, L)
local run = { n = P.n, ds = P.ds, a1 = P.a, a2 = P.a, a3 = P.c, b1 = P.b, b2 = P.b, b3 = P.b,
              bow = P.bow, mu = P.mu, eps = P.eps, t_end = P.t_end, output = P.out }
for k, v in pairs(whirling.stepping(P, rodlab.args())) do run[k] = v end
if P.torque ~= 0 then run.torque = P.torque else run.rate = P.rate ~= 0 and P.rate or P.factor * wc end

print(string.format("rod L = %g um (n = %d), A = %g, C = %g, mu = %g, eps = %g; zeta_r = %.4g",
  L, P.n, P.a, P.c, P.mu, P.eps, zr))
print(string.format("theory: omega_c = 8.9 A/(zeta_r L^2) = %.5g rad/s, torque there 8.9 A/L = %.5g",
  wc, whirling.critical_torque(P.a, L)))
print(run.torque and string.format("motor: set torque %.5g", run.torque)
  or string.format("motor: set rate %.5g rad/s (%.3g omega_c)", run.rate, run.rate / wc))
local R = whirling.run(run)
if R.error then error(R.error, 0) end
local S = R.steady
print(string.format("%s: %d steps, %d flow evaluations, t = %g s, %.1f s wall", P.method, R.steps,
  R.stats.flow_evaluations, P.t_end, R.wall))
print(string.format("steady (last 30%%): tip %.4g um from the axis (%.3g L; growing %+.2g%%, at %s 1/s), %s",
  S.tip, S.tip / L, 100 * S.growth, S.growth_rate and string.format("%+.4g", S.growth_rate) or "-",
  whirling.state(R, L, P.threshold)))
print(string.format("precession %s rad/s; motor torque %.5g, rate %.5g rad/s, power %.5g (dissipation %.5g)",
  S.precession and string.format("%.5g", S.precession) or "-", S.torque, S.rate, S.power, S.dissipation))
print(string.format("twist density: %.4g at the motor, %.4g mid-rod, %.4g at the tip (1/um); twirling theory at the motor zeta_r W L / C = %.4g",
  R.twist.k3[1], R.twist.k3[#R.twist.k3 // 2], R.twist.k3[#R.twist.k3], zr * S.rate * L / P.c))
if P.out ~= "" then print("wrote " .. P.out) end
return R
