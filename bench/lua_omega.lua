-- The cost of a Lua-function Omega(s,t) against the C-native wave, at M = 100
-- (Table 4.9 standard wave: kappa 0.1, tau 0.3, sigma 2e4), one thread so
-- that os.clock (process CPU time) is the step's own time. Median of 7.
--   rodlab run bench/lua_omega.lua [steps=2000]
local steps = rodlab.arg("steps", 2000)
local kappa, tau, sigma = 0.1, 0.3, 2e4

local function new_sim()
  local rod = rodlab.rod { n = 100, ds = 0.1 }
  local sim = rodlab.sim { rods = { rod }, mu = 8.9e-8, eps = 0.5, dt = 1e-7, threads = 1 }
  return rod, sim
end

local function median(t)
  table.sort(t)
  return t[(#t + 1) // 2]
end

local function time_steps(set_omega)
  local rod, sim = new_sim()
  set_omega(rod)
  sim:step(100) -- warm up
  local t = {}
  for k = 1, 7 do
    local c0 = os.clock()
    sim:step(steps)
    t[k] = (os.clock() - c0) / steps
  end
  return median(t), rod
end

local cos, sin = math.cos, math.sin
local t_wave, rw = time_steps(function(rod)
  rod:intrinsic(rodlab.wave.helical { kappa = kappa, tau = tau, sigma = sigma })
end)
local t_fn, rf = time_steps(function(rod)
  rod:intrinsic(function(s, t)
    local ph = tau * (s + sigma * t)
    return kappa * cos(ph), -kappa * sin(ph), 0
  end)
end)
-- Same Omega: the two runs must agree to round-off.
local pw, pf = rw:positions(), rf:positions()
local dmax = 0
for i = 1, #pw do
  for c = 1, 3 do dmax = math.max(dmax, math.abs(pw[i][c] - pf[i][c])) end
end
print(string.format("M = 100, %d steps x 7, 1 thread", steps))
print(string.format("  C-native wave   %8.2f us/step", 1e6 * t_wave))
print(string.format("  Lua function    %8.2f us/step", 1e6 * t_fn))
print(string.format("  overhead        %8.2f us/step (%.2f us per call of 99), x%.2f",
                    1e6 * (t_fn - t_wave), 1e6 * (t_fn - t_wave) / 99, t_fn / t_wave))
print(string.format("  max |x_wave - x_fn| = %.3g um", dmax))
