-- Generated calls of the Lua API: a seeded random sequence of option tables
-- (known, misspelled and NUL-holding keys; numbers out of range, NaN,
-- infinities, huge integers; tables whose metamethods close objects) and
-- object lifetimes (rods and sims closed, collected or __gc-called inside
-- their own Omega and stop functions, stepped from coroutines, shared
-- between sims). Every call runs under pcall: it may fail, with a message,
-- but the process must survive, and under the ASan build (tools/test.sh) and
-- valgrind (tools/valgrind.sh) touch no freed or foreign memory.
--   rodlab run tests/lua/test_fuzz_api.lua [seed=1] [ops=1500]
-- The sequence of calls depends on the seed only.
local seed = rodlab.arg("seed", 1)
local nops = rodlab.arg("ops", 1500)
local t = require("rodlab.testing").new("test_fuzz_api")
math.randomseed(seed)

local function pick(list) return list[math.random(#list)] end
local function chance(p) return math.random() < p end

local rods, sims, waves, files = {}, {}, {}, {}
local function keep(pool, x) if #pool < 12 then pool[#pool + 1] = x else pool[math.random(#pool)] = x end end
local function any_object()
  local pool = pick{ rods, sims, waves, files }
  return #pool > 0 and pick(pool) or nil
end
-- Mostly an object still open, sometimes a closed one.
local function open_one(pool)
  for _ = 1, 4 do
    local x = pick(pool)
    if not tostring(x):find("closed", 1, true) or chance(0.1) then return x end
  end
  return pick(pool)
end

local close_any -- defined below: closes, collects or __gc's something

local numbers = { 0, -1, 1, 2, 3, 10, 0.5, 1e-7, 8.9e-8, 1e308, -1e308, math.huge, -math.huge,
                  0 / 0, math.maxinteger, math.mininteger, (1 << 32) + 2, (1 << 61) + 1, 2 ^ 53,
                  -0.0, 1 / 3 }

-- A value of any kind, small structures included.
local function value(depth)
  depth = depth or 0
  local k = math.random(10)
  if k <= 4 then return pick(numbers)
  elseif k == 5 then return pick{ "", "x", "a\0b", "run.h5", ("y"):rep(300), "1e3" }
  elseif k == 6 then return chance(0.5)
  elseif k == 7 then return nil
  elseif k == 8 and depth < 2 then
    local tbl = {}
    for i = 1, math.random(0, 4) do tbl[i] = value(depth + 1) end
    if chance(0.3) then
      setmetatable(tbl, { __index = function() close_any() end,
                          __len = function() close_any(); return 3 end })
    end
    return tbl
  elseif k == 9 then return any_object()
  else return function(...) return value(2), value(2), value(2) end
  end
end

local keys = {
  rod = { "n", "ds", "helix", "points", "frames", "perturb" },
  sim = { "rods", "mu", "eps", "dt", "threads" },
  run = { "t_end", "steps", "stop", "check_every", "output", "every", "overwrite", "progress" },
  moduli = { "a1", "a2", "a3", "b1", "b2", "b3" },
  tether = { "node", "stiffness", "anchor" },
  wave = { "kappa", "kappa1", "kappa2", "tau", "sigma" },
}

-- An option table: mostly sensible values for the known keys, then noise.
local function options(kind, sensible)
  local o = {}
  for _, key in ipairs(keys[kind]) do
    if sensible[key] ~= nil and chance(0.9) then o[key] = chance(0.9) and sensible[key] or value()
    elseif chance(0.1) then o[key] = value() end
  end
  if chance(0.15) then o[pick(keys[kind]) .. pick{ "x", "\0", "_" }] = value() end
  if chance(0.05) then o[1] = value() end
  return o
end

local function frames_of(n)
  local pts, frs = {}, {}
  for k = 1, n do
    pts[k] = { 0, 0, 0.1 * (k - 1) }
    frs[k] = { { 1, 0, 0 }, { 0, 1, 0 }, { 0, 0, 1 } }
  end
  return pts, frs
end

-- An Omega function with a random behaviour; what evaluates other rods
-- does so on its first call only (n - 1 calls per evaluation would make
-- the nesting exponential).
local function omega_fn(rod_ref)
  local mode, calls = math.random(8), 0
  return function(s, time)
    calls = calls + 1
    if mode == 1 then error("omega fails") end
    if mode == 2 then return "x", 0, 0 end
    if mode == 3 then close_any() end
    if mode == 4 and rod_ref[1] then rod_ref[1]:close() end
    if mode == 5 and calls == 1 and #sims > 0 then local x = pick(sims); pcall(x.step, x, 1) end
    if mode == 6 then collectgarbage() end
    if mode == 7 and calls == 1 and #rods > 0 then local x = pick(rods); pcall(x.energy, x) end
    return 0.1 * math.cos(s + time), 0, 0.2
  end
end

-- Step counts and end times: small, or refused (never a long run: a count
-- the step counter can hold is accepted).
local counts = { 0, 1, 2, 3, -1, 0 / 0, 1.5, math.mininteger, "2", true }
local ends = { 1e-7, 3e-7, 0, -1e-7, 0 / 0, math.huge, -math.huge, "1e-7" }

local function stop_fn()
  local mode = math.random(6)
  return function(sim)
    if mode == 1 then error("stop fails") end
    if mode == 2 then sim:close() end
    if mode == 3 then close_any() end
    if mode == 4 then pcall(sim.step, sim, 1) end
    if mode == 5 then coroutine.wrap(function() local x = pick(sims); pcall(x.step, x, 1) end)() end
    return chance(0.3)
  end
end

function close_any()
  local x = any_object()
  if not x then return end
  local how = math.random(3)
  if how == 1 and x.close then pcall(x.close, x)
  elseif how == 2 then local mt = getmetatable(x); if mt and mt.__gc then pcall(mt.__gc, x) end
  else collectgarbage() end
end

local outputs = 0
local ops = {
  function() -- a rod
    local n = pick{ 2, 3, 5, 10, 20, value() }
    local o = options("rod", { n = n, ds = 0.1, perturb = chance(0.5) and 1e-3 or nil,
                               helix = chance(0.3) and { radius = 0.5, rise = 2.5 } or nil })
    if chance(0.2) then o.helix, o.perturb, o.points, o.frames = nil, nil, frames_of(math.random(2, 8)) end
    local r = rodlab.rod(o)
    keep(rods, r)
  end,
  function() -- moduli, intrinsic, tether
    local r = open_one(rods)
    local k = math.random(4)
    if k == 1 then r:moduli(options("moduli", { a1 = 3.5e-3, a2 = 3.5e-3, a3 = 3.5e-3, b1 = 0.8, b2 = 0.8, b3 = 0.8 }))
    elseif k == 2 then r:tether(options("tether", { node = math.random(0, 12), stiffness = 1, anchor = { 0, 0, 0 } }))
    elseif k == 3 then r:intrinsic(omega_fn({ r }))
    else r:intrinsic(pick{ { 1, 0, 1.5 }, { 0 / 0, 0, 0 }, waves[1] or { 0, 0, 0 }, value() }) end
  end,
  function() -- rod queries
    local r = open_one(rods)
    local m = pick{ "positions", "frames", "energy", "segment_energy", "strains", "tethers", "moduli" }
    r[m](r, value())
    local _ = r.n, r.length, tostring(r)
    r:omega(pick(numbers), pick(numbers))
  end,
  function() -- a wave
    keep(waves, rodlab.wave.helical(options("wave", { kappa = 0.1, tau = 0.3, sigma = 2e4,
                                                      kappa1 = chance(0.2) and 0.1 or nil })))
  end,
  function() -- a sim over some rods
    local list = {}
    for i = 1, math.random(1, 3) do list[i] = chance(0.95) and open_one(rods) or value() end
    keep(sims, rodlab.sim(options("sim", { rods = list, mu = 8.9e-8, eps = 0.5, dt = 1e-7, threads = math.random(1, 2) })))
  end,
  function() -- steps, maybe from a coroutine
    local s = open_one(sims)
    if chance(0.3) then
      coroutine.wrap(function() s:step(math.random(0, 3)) end)()
    else
      s:step(pick(counts))
    end
  end,
  function() -- a run
    local s = open_one(sims)
    local o = options("run", { steps = math.random(0, 4), check_every = 1, progress = false,
                               stop = chance(0.5) and stop_fn() or { energy_below = pick(numbers) } })
    o.steps = chance(0.8) and math.random(0, 4) or pick(counts)
    o.t_end = chance(0.2) and pick(ends) or nil
    if o.t_end and chance(0.5) then o.steps = nil end
    if o.output ~= nil then
      outputs = outputs + 1
      o.output, o.overwrite = "test_fuzz_api_" .. (outputs % 4) .. ".h5", true
    end
    s:run(o)
    if o.output and chance(0.5) then keep(files, rodlab.open(o.output)) end
  end,
  function() -- sim queries
    local s = open_one(sims)
    local m = pick{ "energy", "velocities", "angular_velocities", "rods", "stats", "threads" }
    s[m](s, m == "threads" and value() or nil)
    local _ = s.t, s.steps, tostring(s)
  end,
  function() -- reading files back
    local f = open_one(files)
    local what = pick{ "/time", "/step", "/rod1/positions", "/rod1", "", "/nosuch", "/energy/total" }
    local m = pick{ "read", "attrs", "list", "records" }
    f[m](f, what)
  end,
  function() close_any() end,
  function() collectgarbage(pick{ "collect", "step" }) end,
}

-- ops that need an object of a pool make one first while the pool is empty
local needs = { [2] = rods, [3] = rods, [5] = rods, [6] = sims, [7] = sims, [8] = sims, [9] = files }
local makes = { [rods] = 1, [sims] = 5, [files] = 7 }

local failures, passes, bad_errors = 0, 0, 0
for i = 1, nops do
  local op = math.random(#ops)
  local pool = needs[op]
  while pool and #pool == 0 do
    op = makes[pool]
    pool = needs[op]
  end
  local ok, msg = pcall(ops[op])
  if ok then
    passes = passes + 1
  else
    failures = failures + 1
    if type(msg) ~= "string" then
      bad_errors = bad_errors + 1
      io.stderr:write(("op %d (kind %d): error object %s\n"):format(i, op, tostring(msg)))
    end
  end
end
for _, f in ipairs(files) do pcall(f.close, f) end
for k = 0, 3 do os.remove("test_fuzz_api_" .. k .. ".h5"); os.remove("test_fuzz_api_" .. k .. ".xdmf") end
print(("test_fuzz_api: seed %d, %d calls: %d returned, %d raised an error"):format(seed, nops, passes, failures))
t.check(passes > nops // 10 and failures > nops // 10, "the calls mix successes and errors")
t.check(bad_errors == 0, bad_errors .. " errors without a message")
t.report()
