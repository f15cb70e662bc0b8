-- The dense linear algebra (kernel/dense.c, LAPACK): sim:mobility()'s
-- eigenvalues (M48) on straight rods, and the clamps' reaction solve (M41)
-- as the extra cost per forward-Euler step of K clamps on a rod of 120
-- nodes (the solve of 6K unknowns and the reactions' flow, O(K^3 + K n)).
-- One thread, os.clock (process CPU time), median of 5.
--   rodlab run bench/dense.lua [steps=200]
local steps = rodlab.arg("steps", 200)

local function median(t)
  table.sort(t)
  return t[(#t + 1) // 2]
end

local function sim_of(rod)
  return rodlab.sim { rods = { rod }, mu = 8.9e-8, eps = 0.5, dt = 1e-7, threads = 1 }
end

for _, n in ipairs { 50, 100, 200 } do
  local sim = sim_of(rodlab.rod { n = n, ds = 0.1 })
  local t, cond = {}, nil
  for k = 1, 5 do
    local c0 = os.clock()
    cond = sim:mobility().condition
    t[k] = os.clock() - c0
  end
  print(string.format("mobility of %3d nodes (%4d x %4d): %8.4f s, condition %.6e", n, 6 * n, 6 * n,
                      median(t), cond))
end

-- per step, K clamps on every (120 // K)-th node, less the same rod free
local function per_step(K)
  local rod = rodlab.rod { n = 120, ds = 0.1 }
  for k = 1, K do rod:clamp { node = 1 + (k - 1) * (120 // K) } end
  local sim = sim_of(rod)
  sim:step(10) -- warm up
  local t = {}
  for k = 1, 5 do
    local c0 = os.clock()
    sim:step(steps)
    t[k] = (os.clock() - c0) / steps
  end
  return median(t)
end
local free = per_step(0)
print(string.format("step of 120 free nodes: %.1f us", 1e6 * free))
for _, K in ipairs { 1, 4, 10, 20, 40 } do
  print(string.format("%2d clamps (%3d unknowns): +%.1f us per step", K, 6 * K, 1e6 * (per_step(K) - free)))
end
