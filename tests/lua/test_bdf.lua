-- method = "bdf" from Lua (docs/lua-api.md "Error-controlled stepping"):
-- options and their errors, a Lua Omega, t_end, every_t, energy_below,
-- stats, the HDF5 attributes; and the stats of Euler.
local T = require("rodlab.testing").new("test_bdf.lua")
local check, err = T.check, T.fails

local function standard()
  local rod = rodlab.rod{ n = 100, ds = 0.1 }
  rod:intrinsic{ 1, 0, math.pi / 2 }
  return rod
end

-- options
local rod = standard()
err(function() rodlab.sim{ rods = { rod }, mu = 8.9e-8, eps = 0.5, method = "bdf", dt = 1e-7 } end,
    "'dt' is an option of method = \"euler\"; method \"bdf\" chooses its steps")
err(function() rodlab.sim{ rods = { rod }, mu = 8.9e-8, eps = 0.5, dt = 1e-7, rtol = 1e-6 } end,
    "'rtol' is an option of method = \"bdf\"")
err(function() rodlab.sim{ rods = { rod }, mu = 8.9e-8, eps = 0.5, method = "rk4" } end,
    "'method' must be \"euler\" or \"bdf\", got 'rk4'")
err(function() rodlab.sim{ rods = { rod }, mu = 8.9e-8, eps = 0.5, method = "bdf", rtol = 0 } end,
    "'rtol' must be in (0, 1)")
err(function() rodlab.sim{ rods = { rod }, mu = 8.9e-8, eps = 0.5, method = "bdf", atol = -1 } end,
    "'atol' must be a finite number >= 0")
err(function() rodlab.sim{ rods = { rod }, mu = 8.9e-8, eps = 0.5, method = "bdf", dt_max = 0 } end,
    "'dt_max' must be a positive time")
err(function() rodlab.sim{ rods = { rod }, mu = 8.9e-8, eps = 0.5 } end, "'dt'")

local sim = rodlab.sim{ rods = { rod }, mu = 8.9e-8, eps = 0.5, method = "bdf", rtol = 1e-6 }
check(sim.method == "bdf" and sim.rtol == 1e-6 and sim.atol == 0 and sim.dt == nil, "fields")
check(tostring(sim):find("bdf, rtol = 1e-06", 1, true), "tostring: " .. tostring(sim))
err(function() sim:run{ t_end = 1e-5, every_t = 1e-6 } end, "'every_t' needs 'output'")
err(function() sim:run{ t_end = 1e-5, output = "x.h5", every = 2, every_t = 1e-6 } end,
    "give 'every' or 'every_t', not both")

-- a step is one step of the solver; t_end is hit exactly
sim:step(3)
check(sim.steps == 3 and sim.t > 0, "sim:step(3): " .. sim.steps .. " steps, t = " .. sim.t)
local why = sim:run{ t_end = 2e-5, output = "bdf_api.h5", every_t = 5e-6, overwrite = true,
                     progress = false }
check(why == "t_end" and sim.t == 2e-5, "t_end exactly: " .. tostring(sim.t))
local st = sim:stats()
check(st.steps == sim.steps and st.flow_evaluations > st.steps and st.jacobians >= 1 and
      st.linear_iterations > 0 and st.rejected >= 0, "stats")
local f = rodlab.open("bdf_api.h5")
local t = f:read("/time")
-- the start (t > 0 after the 3 steps), 5e-6, 1e-5, 1.5e-5 and 2e-5 (the end, recorded once)
check(#t == 5 and t[2] == 5e-6 and t[3] == 1e-5 and t[5] == 2e-5,
      "records at the start, the multiples of every_t and the end: " .. table.concat(t, " "))
local a = f:attrs("/")
check(a.method == "bdf" and a.rtol == 1e-6 and a.atol == 0, "method, rtol, atol attributes")
check(a.stats_steps == sim.steps and a.stats_flow_evaluations == st.flow_evaluations and
      a.stats_jacobians == st.jacobians and a.stats_linear_iterations == st.linear_iterations and
      a.stats_rejected == st.rejected, "stats attributes")
local fr = f:read("/rod1/frames")
local worst = 0
for r = 1, #fr do
  for k = 1, 100 do
    local D = fr[r][k]
    for i = 1, 3 do for j = 1, 3 do
      local dot = D[i][1] * D[j][1] + D[i][2] * D[j][2] + D[i][3] * D[j][3]
      worst = math.max(worst, math.abs(dot - (i == j and 1 or 0)))
    end end
  end
end
check(worst < 1e-12, "frames in every record orthonormal: " .. worst)
f:close()

-- energy_below: stops at the crossing, with E there to the tolerance
local why2 = sim:run{ stop = { energy_below = 1e-2 } }
local e = sim:energy().total
check(why2 == "energy_below" and math.abs(e - 1e-2) < 1e-6 and sim.t > 5.40e-4 and sim.t < 5.41e-4,
      ("energy_below at t = %.9g, E = %.12g"):format(sim.t, e))

-- a Lua Omega gives the C wave's run
local fn = rodlab.rod{ n = 30, ds = 0.1 }
fn:intrinsic(function(s, tt)
  return 0.1 * math.cos(0.3 * (s + 2e4 * tt)), -0.1 * math.sin(0.3 * (s + 2e4 * tt)), 0
end)
local wv = rodlab.rod{ n = 30, ds = 0.1 }
wv:intrinsic(rodlab.wave.helical{ kappa = 0.1, tau = 0.3, sigma = 2e4 })
local sf = rodlab.sim{ rods = { fn }, mu = 8.9e-8, eps = 0.5, method = "bdf", rtol = 1e-8 }
local sw = rodlab.sim{ rods = { wv }, mu = 8.9e-8, eps = 0.5, method = "bdf", rtol = 1e-8 }
sf:run{ t_end = 5e-5 }
sw:run{ t_end = 5e-5 }
local xf, xw, dmax = fn:positions(), wv:positions(), 0
for i = 1, 30 do for c = 1, 3 do dmax = math.max(dmax, math.abs(xf[i][c] - xw[i][c])) end end
check(dmax < 1e-12, "Lua Omega and the C wave agree: " .. dmax)
check(xw[30][1] ~= 0, "the wave moves the rod")

-- a failing Lua Omega: its message
local bad = rodlab.rod{ n = 10, ds = 0.1 }
local calls = 0
bad:intrinsic(function()
  calls = calls + 1
  if calls > 30 then error("no more") end
  return 1, 0, 0
end)
local sb = rodlab.sim{ rods = { bad }, mu = 8.9e-8, eps = 0.5, method = "bdf" }
err(function() sb:run{ t_end = 1e-3 } end, "no more")

-- Euler's stats and fields
local se = rodlab.sim{ rods = { standard() }, mu = 8.9e-8, eps = 0.5, dt = 1e-7 }
se:step(5)
local es = se:stats()
check(es.steps == 5 and es.flow_evaluations == 5 and es.jacobians == 0 and
      es.linear_iterations == 0 and es.rejected == 0, "euler stats")
check(se.method == "euler" and se.rtol == nil and se.dt == 1e-7, "euler fields")

-- a motor-driven clamp under bdf: the reactions, the work and the prescribed
-- motion as under Euler, to the solver's tolerance
local function twirl(method)
  local rod = rodlab.rod{ n = 21, ds = 0.1 }
  rod:clamp{ node = 1, rotate = { axis = { 0, 0, 1 }, rate = 2000 } }
  local o = { rods = { rod }, mu = 8.9e-8, eps = 0.5 }
  if method == "bdf" then o.method, o.rtol = "bdf", 1e-6 else o.dt = 1e-7 end
  local sim = rodlab.sim(o)
  sim:run{ t_end = 2e-3 }
  return sim:reactions()[1], sim:work(), rod:frames()[1][1], rod:positions()[1], sim:stats()
end
local re, we, de = twirl("euler")
local rb, wb, db, xb, stb = twirl("bdf")
check(math.abs(rb.torque[3] / re.torque[3] - 1) < 1e-4, "motor torque bdf/euler: " .. rb.torque[3] / re.torque[3])
check(math.abs(wb.motor_work / we.motor_work - 1) < 1e-4, "motor work bdf/euler: " .. wb.motor_work / we.motor_work)
check(math.abs(db[1] - math.cos(4)) < 1e-4 and math.abs(db[2] - math.sin(4)) < 1e-4,
      "the clamped frame turned by rate t = 4 rad: " .. db[1] .. " " .. db[2])
check(xb[1] == 0 and xb[2] == 0 and xb[3] == 0, "the clamped node stays put")
check(stb.flow_evaluations < 2000, "bdf needs far fewer flow evaluations: " .. stb.flow_evaluations)

-- max_order: 2 (A-stable) keeps a relaxed rod at rest over thousands of
-- relaxation times, where order 5's long steps let the energy grow again
local so = rodlab.sim{ rods = { standard() }, mu = 8.9e-8, eps = 0.5, method = "bdf", rtol = 1e-4,
                       max_order = 2 }
so:run{ t_end = 2 }
check(so:energy().total < 1e-5, "order 2 stays at rest to t = 2 s: " .. so:energy().total)
local s5 = rodlab.sim{ rods = { standard() }, mu = 8.9e-8, eps = 0.5, method = "bdf", rtol = 1e-4 }
local ok5, msg5 = pcall(s5.run, s5, { t_end = 2 })
check(ok5 or msg5:find("'max_order' (2 is A-stable)", 1, true), "a stop of order 5 names the cure: " .. tostring(msg5))
err(function() rodlab.sim{ rods = { standard() }, mu = 8.9e-8, eps = 0.5, method = "bdf", max_order = 6 } end,
    "'max_order' must be in 1..5, got 6")
err(function() rodlab.sim{ rods = { standard() }, mu = 8.9e-8, eps = 0.5, dt = 1e-7, max_order = 2 } end,
    "'max_order' is an option of method = \"bdf\"")

T.report()
