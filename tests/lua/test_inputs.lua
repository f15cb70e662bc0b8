-- Sizes and counts from Lua: each once wrapped a size product or overflowed
-- a counter (rodlab.rod{ n = (1<<61)+1 } crashed); each is now a clear
-- error, or, for a __len that lies, ignored (tables are read raw).
local t = require("rodlab.testing").new("test_inputs")
local check, err = t.check, t.fails


err(function() rodlab.rod{ n = (1 << 61) + 1, ds = 0.1 } end,
    "'n' must be at least 2 nodes and at most 2^28, got 2305843009213693953")
err(function() rodlab.rod{ n = math.maxinteger, ds = 0.1 } end, "at most 2^28")

local lying = { __len = function() return 1 << 61 end }
local I = { { 1, 0, 0 }, { 0, 1, 0 }, { 0, 0, 1 } }
local pts = setmetatable({ { 0, 0, 0 }, { 0, 0, 0.1 } }, lying)
local frs = setmetatable({ I, I }, lying)
local r = rodlab.rod{ ds = 0.1, points = pts, frames = frs }
check(r.n == 2, "points and frames with a __len of 2^61: their raw length counts")
local s, kappa = rodlab.strains(frs, 0.1)
check(#s == 1 and kappa[1] == 0, "rodlab.strains with a __len of 2^61")
local sim = rodlab.sim{ rods = setmetatable({ r }, lying), mu = 8.9e-8, eps = 0.5, dt = 1e-7 }
check(#sim:rods() == 1, "rods with a __len of 2^61")

sim:step(1)
err(function() sim:step(math.maxinteger) end, "steps would take the step count past")
err(function() sim:run{ steps = math.maxinteger } end, "would take the step count past")
err(function() sim:run{ t_end = 1e300 } end, "more steps of dt")
err(function() sim:run{ stop = { energy_below = 0 / 0 } } end, "'energy_below' must be a number, got nan")
err(function() sim:run{ steps = 1, check_every = 0 } end, "'check_every' must be >= 1, got 0")
check(sim.steps == 1, "no refused call stepped")

t.report()
