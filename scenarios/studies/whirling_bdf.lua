-- bdf against forward Euler on scenarios/whirling.lua's rod (docs/whirling.md
-- "Forward Euler or bdf"): for each rate, one Euler run and one bdf run per
-- setting, all from the same bowed start; prints each run's state, steady
-- tip distance and its growth rate, motor torque and precession, its solver
-- steps, flow evaluations and wall time, and the differences from Euler.
-- Parameters (name=value): n = 51 (L = 5 um), ds = 0.1, a = 3.5e-3, c = 3.5e-3,
--   b = 0.8, mu = 8.9e-8, eps = 0.5, bow = 0.01, t_end = 0.08 s,
--   factors = "0.625,0.6875,0.71875,0.75,1.0,1.5" (rates / omega_c),
--   settings = "1e-4/5,1e-5/5,1e-6/5,1e-6/2" (rtol/max_order of each bdf run),
--   sample_t = 5e-4 s, euler = true (false: bdf only), dt = 1e-7 s (Euler's),
--   threshold = 0.05. About 2 minutes here, the Euler runs most of it.
--   rodlab run scenarios/studies/whirling_bdf.lua factors=0.75,1.0 settings=1e-6/5
local whirling = require("rodlab.whirling")

local P = {}
for k, v in pairs { n = 51, ds = 0.1, a = 3.5e-3, c = 3.5e-3, b = 0.8, mu = 8.9e-8, eps = 0.5, bow = 0.01,
                    t_end = 0.08, factors = "0.625,0.6875,0.71875,0.75,1.0,1.5",
                    settings = "1e-4/5,1e-5/5,1e-6/5,1e-6/2",
                    sample_t = 5e-4, euler = true, dt = 1e-7, threshold = 0.05 } do
  P[k] = rodlab.arg(k, v)
end
local L = (P.n - 1) * P.ds
local wc = whirling.critical_rate(P.a, whirling.zeta_r(P.mu, P.eps), L)

local function list(text, item)
  local out = {}
  for x in tostring(text):gmatch("[^,]+") do out[#out + 1] = item(x) end
  return out
end
local factors = list(P.factors, tonumber)
local settings = list(P.settings, function(x)
  local rtol, order = x:match("^([^/]+)/(%d)$")
  if not rtol then error("settings: '" .. x .. "' must be rtol/max_order, e.g. 1e-6/5", 0) end
  return { rtol = tonumber(rtol), max_order = math.tointeger(tonumber(order)) }
end)

local function run(f, S)
  local Q = { n = P.n, ds = P.ds, a1 = P.a, a2 = P.a, a3 = P.c, b1 = P.b, b2 = P.b, b3 = P.b, bow = P.bow,
              rate = f * wc, mu = P.mu, eps = P.eps, t_end = P.t_end, sample_t = P.sample_t }
  for k, v in pairs(S) do Q[k] = v end
  local R = whirling.run(Q)
  if R.error then error(R.error, 0) end
  return R
end

print(string.format("L = %g um, omega_c = %.6g rad/s, t_end = %g s, samples every %g s", L, wc, P.t_end,
  P.sample_t))
print("| rate / omega_c | method | state | tip (um) | growth rate (1/s) | motor torque | precession (rad/s) | steps | flow evaluations | wall (s) | tip / Euler - 1 | torque / Euler - 1 |")
print("|---|---|---|---|---|---|---|---|---|---|---|---|")
local function row(f, what, R, E)
  local S = R.steady
  local dtip = E and string.format("%+.2g", S.tip / E.steady.tip - 1) or ""
  local dtor = E and string.format("%+.2g", S.torque / E.steady.torque - 1) or ""
  print(string.format("| %g | %s | %s | %.4g | %s | %.5g | %s | %d | %d | %.1f | %s | %s |", f, what,
    whirling.state(R, L, P.threshold), S.tip, S.growth_rate and string.format("%+.4g", S.growth_rate) or "-",
    S.torque,
    S.precession and S.tip > P.threshold * L and string.format("%.5g", S.precession) or "-", R.steps,
    R.stats.flow_evaluations, R.wall, dtip, dtor))
  io.stdout:flush()
end
for _, f in ipairs(factors) do
  local E = P.euler and run(f, { method = "euler", dt = P.dt }) or nil
  if E then row(f, string.format("euler dt = %g", P.dt), E) end
  for _, s in ipairs(settings) do
    row(f, string.format("bdf %g/%d", s.rtol, s.max_order), run(f, { method = "bdf", rtol = s.rtol,
      max_order = s.max_order }), E)
  end
end
