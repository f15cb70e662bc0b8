-- The Lua API of issue 2, and every error message of bad input.
local T = require("rodlab.testing").new("test_api")
-- err(f, text): f() must fail with a message that holds text and names this
-- script and a line
local check, err = T.check, T.fails

check(require("rodlab") == rodlab, "require 'rodlab' is the global")
check(type(rodlab.version) == "string", "rodlab.version")
local c0 = rodlab.clock()
check(type(c0) == "number" and rodlab.clock() >= c0, "rodlab.clock is monotonic")

-- construction
local rod = rodlab.rod{ n = 100, ds = 0.1 }
check(rod.n == 100 and rod.ds == 0.1 and math.abs(rod.length - 9.9) < 1e-12, "rod fields")
local x = rod:positions()
check(#x == 100 and x[1][3] == 0 and math.abs(x[100][3] - 9.9) < 1e-12, "straight along +z")
local d = rod:frames()
check(#d == 100 and d[1][1][1] == 1 and d[1][3][3] == 1, "identity frames")
local hx = rodlab.rod{ n = 150, ds = 0.1, helix = { radius = 0.5, rise = 2.5 } }
check(hx:positions()[1][1] == 0 and hx.n == 150, "helix rod")
local pr = rodlab.rod{ n = 10, ds = 0.1, perturb = 1e-4 }
check(math.abs(pr:positions()[10][3] - 9 * 0.1 * (1 + 1e-4)) < 1e-14, "perturbed rod")
local pts = rodlab.rod{ ds = 0.1, points = { {0,0,0}, {0,0,0.1}, {0,0,0.2} },
                        frames = { {{1,0,0},{0,1,0},{0,0,1}}, {{1,0,0},{0,1,0},{0,0,1}},
                                   {{1,0,0},{0,1,0},{0,0,1}} } }
check(pts.n == 3, "points + frames rod")
check(tostring(rod):find("100 nodes", 1, true), "rod __tostring")

-- moduli, intrinsic, tether
check(rod:moduli{ a1 = 3.5e-3, a2 = 3.5e-3, a3 = 3.5e-3, b1 = 0.8, b2 = 0.8, b3 = 0.8 } == rod, "moduli chains")
check(rod:moduli().a3 == 3.5e-3, "moduli read back")
rod:intrinsic{ 1, 0, math.pi / 2 }
local o1, o2, o3 = rod:omega(0.05)
check(o1 == 1 and o2 == 0 and o3 == math.pi / 2, "constant Omega")
local w = rodlab.wave.helical{ kappa = 0.1, tau = 0.3, sigma = 2e4 }
check(math.abs(w:period() - 2 * math.pi / (0.3 * 2e4)) < 1e-15, "wave period")
local wr = rodlab.rod{ n = 10, ds = 0.1 }
wr:intrinsic(w)
local a, b = wr:omega(0.25, 1e-4)
check(math.abs(a - 0.1 * math.cos(0.3 * (0.25 + 2e4 * 1e-4))) < 1e-15
      and math.abs(b + 0.1 * math.sin(0.3 * (0.25 + 2e4 * 1e-4))) < 1e-15, "Eq. 4.11 in C")
local fr = rodlab.rod{ n = 10, ds = 0.1 }
fr:intrinsic(function(s, t) return 0.1 * math.cos(0.3 * (s + 2e4 * t)), -0.1 * math.sin(0.3 * (s + 2e4 * t)), 0 end)
local fa, fb = fr:omega(0.25, 1e-4)
check(fa == a and fb == b, "Lua Omega agrees with the C wave")
local tr = rodlab.rod{ n = 20, ds = 0.1 }
tr:tether{ node = 1, stiffness = 50, anchor = { 0, 0, 0 } }
check(#tr:tethers() == 1 and tr:tethers()[1].stiffness == 50, "tether recorded")

-- sim
local sim = rodlab.sim{ rods = { rod }, mu = 8.9e-8, eps = 0.5, dt = 1e-7 }
check(sim.t == 0 and sim.steps == 0, "fresh sim")
local e0 = sim:energy()
check(e0.total > 0 and math.abs(e0.total - (e0.bend + e0.twist + e0.shear + e0.stretch + e0.tether)) < 1e-15, "energy split")
sim:step(10)
check(sim.steps == 10 and math.abs(sim.t - 1e-6) < 1e-18, "step count and time")
check(sim:energy().total < e0.total, "relaxing")
check(#sim:velocities() == 100 and #sim:velocities()[1] == 3, "velocities")
local why, info = sim:run{ stop = { energy_below = 1e-2 }, check_every = 1 }
check(why == "energy_below" and sim.steps == 5405, "Table 4.3 standard case: " .. tostring(sim.steps))
check(info.steps == 5395, "run reports its own steps")

-- a Lua Omega agrees with the C-native wave step by step
local r1 = rodlab.rod{ n = 30, ds = 0.1 }
r1:intrinsic(rodlab.wave.helical{ kappa = 0.1, tau = 0.3, sigma = 2e4 })
local r2 = rodlab.rod{ n = 30, ds = 0.1 }
r2:intrinsic(function(s, t) local p = 0.3 * (s + 2e4 * t); return 0.1 * math.cos(p), -0.1 * math.sin(p), 0 end)
local s1 = rodlab.sim{ rods = { r1 }, mu = 8.9e-8, eps = 0.5, dt = 1e-7 }
local s2 = rodlab.sim{ rods = { r2 }, mu = 8.9e-8, eps = 0.5, dt = 1e-7 }
s1:step(200); s2:step(200)
local p1, p2 = r1:positions(), r2:positions()
local same = true
for k = 1, 30 do for c = 1, 3 do same = same and p1[k][c] == p2[k][c] end end
check(same, "Lua Omega gives the same trajectory as the C wave")

-- stop function
local sf = rodlab.sim{ rods = { rodlab.rod{ n = 10, ds = 0.1 } }, mu = 8.9e-8, eps = 0.5, dt = 1e-7 }
check(sf:run{ stop = function(s) return s.steps >= 7 end } == "stop" and sf.steps == 7, "stop function")
check(sf:run{ t_end = 2e-6 } == "t_end" and sf.steps == 20, "t_end")
check(sf:run{ steps = 5 } == "steps" and sf.steps == 25, "steps")

-- errors: keys, types, ranges, each with the script line
err(function() rodlab.rod{ nn = 100, ds = 0.1 } end, "unknown key 'nn' (= 100); did you mean 'n'?")
err(function() rodlab.rod{ n = "ten", ds = 0.1 } end, "key 'n' must be an integer, got string 'ten'")
err(function() rodlab.rod{ n = 1, ds = 0.1 } end, "'n' must be at least 2 nodes, got 1")
err(function() rodlab.rod{ n = 10 } end, "missing key 'ds'")
err(function() rodlab.rod{ n = 10, ds = -0.1 } end, "'ds' must be a positive number")
err(function() rodlab.rod{ n = 10, ds = 0.1, helix = { radius = 0.5, rsie = 2.5 } } end, "unknown key 'rsie'")
err(function() rodlab.rod{ n = 10, ds = 0.1, helix = { radius = 0.5 } } end, "missing key 'rise'")
err(function() rodlab.rod{ ds = 0.1, points = { {0,0,0}, {0,0,0.1} } } end, "'points' needs 'frames'")
err(function() rodlab.rod{ ds = 0.1, points = { {0,0,0}, {0,0,"x"} }, frames = {} } end, "where a number belongs")
err(function() rod:moduli{ a4 = 1 } end, "unknown key 'a4'")
err(function() rod:moduli{ a1 = "stiff" } end, "key 'a1' must be a number, got string 'stiff'")
err(function() rod:moduli{ b1 = -1 } end, "'b1' must be a finite number >= 0")
err(function() rod:intrinsic{ 1, 0 } end, "must hold 3 numbers, got 2")
err(function() rod:intrinsic("helix") end, "expected {O1, O2, O3}, a rodlab.wave or a function(s, t)")
err(function() rodlab.wave.helical{ kappa = 0.1, tau = 0.3 } end, "missing key 'sigma'")
err(function() rodlab.wave.helical{ kapa = 0.1, tau = 0.3, sigma = 1 } end, "unknown key 'kapa'")
err(function() tr:tether{ node = 0, stiffness = 1 } end, "'node' must be in 1..20, got 0")
err(function() tr:tether{ node = 1, stifness = 1 } end, "unknown key 'stifness'")
err(function() rodlab.sim{ rods = { rod }, mu = 8.9e-8, eps = 0.5, dt = 0 } end, "'dt' must be a positive time step")
err(function() rodlab.sim{ rods = { rod }, mu = 8.9e-8, eps = 0.5, dt = -1e-7 } end, "'dt' must be a positive time step")
err(function() rodlab.sim{ rods = { rod }, mu = 8.9e-8, eps = 0.5 } end, "missing key 'dt'")
err(function() rodlab.sim{ rods = { rod }, mu = "water", eps = 0.5, dt = 1e-7 } end, "key 'mu' must be a number, got string 'water'")
err(function() rodlab.sim{ rods = { rod, rod }, mu = 8.9e-8, eps = 0.5, dt = 1e-7 } end, "rods[2] is rods[1] again")
err(function() rodlab.sim{ rods = { 42 }, mu = 8.9e-8, eps = 0.5, dt = 1e-7 } end, "rods[1] must be a rodlab.rod")
err(function() sim:run{ stpes = 10 } end, "unknown key 'stpes' (= 10); did you mean 'steps'?")
err(function() sim:run{ steps = 10, stop = { energy_blow = 1 } } end, "unknown key 'energy_blow'")
err(function() sim:run{ } end, "give 't_end', 'steps' or a 'stop' criterion")
err(function() sim:run{ steps = 1, every = 10 } end, "'every' needs 'output'")
err(function() sim:step(-1) end, "must be >= 0")

-- an Omega function that fails, or returns garbage, stops the step with its message
local bad = rodlab.rod{ n = 10, ds = 0.1 }
bad:intrinsic(function(s, t) if t > 2e-7 then error("boom") end return 0, 0, 0 end)
local bs = rodlab.sim{ rods = { bad }, mu = 8.9e-8, eps = 0.5, dt = 1e-7 }
err(function() bs:step(10) end, "boom")
check(bs.steps == 3, "steps before the failing Omega: " .. bs.steps)
bad:intrinsic(function(s, t) return 1, "x", 0 end)
err(function() bs:step(1) end, "returned string 'x' as component 2")

-- a blow-up is stopped with the step, the time and the cause
local tet = rodlab.rod{ n = 150, ds = 0.1 }
tet:intrinsic{ 4.4, 0, 5.7188 }
tet:tether{ node = 1, stiffness = 50, anchor = { 0, 0, 0 } }
local ts = rodlab.sim{ rods = { tet }, mu = 8.9e-8, eps = 0.5, dt = 1e-7 }
err(function() ts:run{ steps = 5000 } end, "run went unstable at step")
check(ts.steps < 500, "stopped within a few hundred steps: " .. ts.steps)
-- ... and what it wrote stays readable, with the reason recorded
local tet2 = rodlab.rod{ n = 150, ds = 0.1 }
tet2:intrinsic{ 4.4, 0, 5.7188 }
tet2:tether{ node = 1, stiffness = 50, anchor = { 0, 0, 0 } }
local ts2 = rodlab.sim{ rods = { tet2 }, mu = 8.9e-8, eps = 0.5, dt = 1e-7 }
os.remove("test_api_blowup.h5")
os.remove("test_api_blowup.xdmf") -- a new run refuses to write beside an old one
err(function() ts2:run{ steps = 5000, output = "test_api_blowup.h5", every = 10 } end, "output kept in test_api_blowup.h5")
do
  local f <close> = rodlab.open("test_api_blowup.h5")
  local steps = f:read("/step")
  check(#steps >= 2 and steps[#steps] == ts2.steps, "records up to the last good step: " .. tostring(steps[#steps]))
  check(tostring(f:attrs("/").stop_reason):find("unstable", 1, true), "stop_reason names the blow-up")
  check(f:attrs("/").final_step == ts2.steps, "final_step is the sim's: " .. tostring(f:attrs("/").final_step))
  local x = f:read("/rod1/positions")
  check(#x == #steps and #x[1] == 150, "positions readable")
end
err(function() ts2:run{ steps = 1, output = "test_api_blowup.h5" } end, "test_api_blowup.h5")

-- closing
do
  local r <close> = rodlab.rod{ n = 5, ds = 0.1 }
  check(r.n == 5, "to-be-closed rod")
end
local cr = rodlab.rod{ n = 5, ds = 0.1 }
getmetatable(cr).__close(cr)
err(function() cr:positions() end, "closed rod")

-- C says why it refused; the binding forwards it
err(function() rodlab.rod{ n = 10, ds = 0.1, helix = { radius = 0, rise = 1 } } end, "helix radius must be > 0")
err(function() rodlab.rod{ n = -5, ds = 0.1 } end, "'n' must be in 0..")
err(function() rod:intrinsic{ 1, 0 / 0, 0 } end, "Omega must be finite")
err(function() rodlab.sim{ rods = { w }, mu = 8.9e-8, eps = 0.5, dt = 1e-7 } end, "got a rodlab.wave")
err(function() rodlab.sim{ rods = {}, mu = 8.9e-8, eps = 0.5, dt = 1e-7 } end, "'rods' is empty")

-- integers are range-checked before they are narrowed
err(function() rodlab.sim{ rods = { rod }, mu = 8.9e-8, eps = 0.5, dt = 1e-7, threads = 4294967298 } end,
    "'threads' must be in 1..256, got 4294967298")
err(function() tr:tether{ node = 4294967297, stiffness = 1 } end, "'node' must be in 1..20, got 4294967297")
err(function() sf:run{ steps = math.maxinteger } end, "past")
err(function() sf:run{ steps = 1, check_every = 0 } end, "'check_every' must be >= 1, got 0")
err(function() sf:run{ stop = { energy_below = 0 / 0 } } end, "'energy_below' must be a number, got nan")
err(function() sf:run{ steps = 1, output = "a\0b.h5" } end, "key 'output' holds a NUL byte")

-- option tables are read raw: a metamethod cannot close the object meanwhile
do
  local r = rodlab.rod{ n = 5, ds = 0.1 }
  r:moduli(setmetatable({}, { __index = function() r:close() ; return 1 end }))
  check(r.n == 5 and r:moduli().a1 == 3.5e-3, "an option table's __index is not called")
end

-- stats, and the cache: a query then a step make one Stokes sum
do
  local cs = rodlab.sim{ rods = { rodlab.rod{ n = 10, ds = 0.1 } }, mu = 8.9e-8, eps = 0.5, dt = 1e-7 }
  cs:velocities(); cs:energy(); cs:step(1)
  check(cs:stats().flow_evaluations == 1 and cs:stats().steps == 1, "one Stokes sum for query + step")
end

-- a sim cannot step inside its own stop or Omega function; a close there waits
do
  local r = rodlab.rod{ n = 10, ds = 0.1 }
  local rs = rodlab.sim{ rods = { r }, mu = 8.9e-8, eps = 0.5, dt = 1e-7 }
  err(function() rs:run{ steps = 5, stop = function(s) s:step(1) end } end, "not allowed inside the sim's own stop function")
  check(rs.steps == 0, "no step was taken by the nested call")
  local seen
  rs:run{ steps = 5, stop = function(s) seen = s:energy().total; return false end }
  check(seen ~= nil and rs.steps == 5, "queries are allowed in a stop function")
  r:intrinsic(function(s, t) rs:energy(); return 0, 0, 0 end)
  err(function() rs:step(1) end, "not allowed inside the sim's own Omega function")
  r:intrinsic{ 0, 0, 0 }
  rs:run{ steps = 3, stop = function(s) s:close(); return false end }
  check(tostring(rs) == "rodlab.sim (closed)", "a close in the stop function happens after the run")
  check(r.n == 10, "its rod stays usable")
end

-- closing a rod that a sim holds completes when the sim goes
do
  local r = rodlab.rod{ n = 10, ds = 0.1 }
  local hs = rodlab.sim{ rods = { r }, mu = 8.9e-8, eps = 0.5, dt = 1e-7 }
  r:close()
  hs:step(2)
  check(hs.steps == 2, "the sim steps a rod whose close waits")
  hs:close()
  check(tostring(r) == "rodlab.rod (closed)", "the rod is closed once the sim is")
  local r2 = rodlab.rod{ n = 10, ds = 0.1 }
  local hs2 = rodlab.sim{ rods = { r2 }, mu = 8.9e-8, eps = 0.5, dt = 1e-7 }
  getmetatable(r2).__gc(r2)
  hs2:step(1)
  check(hs2.steps == 1, "__gc called by hand on a held rod waits too")
end

-- the command line reaches the output through the host, not the global arg
do
  arg = { [0] = "forged.lua", "x=1" }
  local cs = rodlab.sim{ rods = { rodlab.rod{ n = 5, ds = 0.1 } }, mu = 8.9e-8, eps = 0.5, dt = 1e-7 }
  os.remove("test_api_cmd.h5")
  os.remove("test_api_cmd.xdmf")
  cs:run{ steps = 1, output = "test_api_cmd.h5" }
  local f <close> = rodlab.open("test_api_cmd.h5")
  local cl = f:attrs("/").command_line
  check(cl:find("test_api.lua", 1, true) and not cl:find("forged", 1, true), "command line: " .. cl)
end

T.report()
