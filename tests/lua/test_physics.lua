-- The Lua side of docs/PHYSICS.md (issue 13): the split of the flow, forces,
-- power, the flow at points, units, the variational torque, the regime
-- warnings and the extra HDF5 records; every error names the key and value.
local T = require("rodlab.testing").new("test_physics")
local err = T.fails

local function maxabs3(list)
  local m = 0
  for _, v in ipairs(list) do m = math.max(m, math.abs(v[1]), math.abs(v[2]), math.abs(v[3])) end
  return m
end

-- Table 4.3's standard case part-way, and Sim 8's wave
local rod = rodlab.rod { n = 100, ds = 0.1 }
rod:intrinsic { 1, 0, math.pi / 2 }
local sim = rodlab.sim { rods = { rod }, mu = 8.9e-8, eps = 0.5, dt = 1e-7 }
T.check(#sim:warnings() == 0, "no warning for the Table 4.3 case: " .. table.concat(sim:warnings(), "; "))
T.check(sim.units == "thesis" and sim.torque == "thesis", "defaults: thesis units and torque")
sim:step(500)

-- parts add up to the total, for u and omega
for _, which in ipairs { "velocities", "angular_velocities" } do
  local total, parts = sim[which](sim), sim[which](sim, { parts = true })
  T.check(#parts.force == 100 and #parts.torque == 100, which .. " parts have the nodes' shape")
  local scale, worst = math.max(maxabs3(parts.force), maxabs3(parts.torque)), 0
  for k = 1, 100 do
    for c = 1, 3 do worst = math.max(worst, math.abs(parts.force[k][c] + parts.torque[k][c] - total[k][c])) end
  end
  T.check(worst <= 1e-13 * scale, string.format("%s: parts add up (%.3g of %.3g)", which, worst, scale))
  T.check(maxabs3(parts.torque) > 1e-3 * scale and maxabs3(parts.force) > 1e-3 * scale, which .. ": both parts matter")
end
err(function() sim:velocities { part = true } end, "unknown key 'part'")
err(function() sim:velocities { parts = 1 } end, "'parts' must be true or false")

-- forces: a free rod's g sum to zero; the power is positive and is the sum of its parts
local f = sim:forces()
local G = { 0, 0, 0 }
for k = 1, 100 do for c = 1, 3 do G[c] = G[c] + f.g[k][c] end end
T.check(math.abs(G[1]) + math.abs(G[2]) + math.abs(G[3]) < 1e-12 * maxabs3(f.g), "free rod: forces sum to zero")
T.check(#f.m == 100, "torques per node")
local P, pp = sim:power()
local u, w = sim:velocities(), sim:angular_velocities()
local direct = 0
for k = 1, 100 do for c = 1, 3 do direct = direct + f.g[k][c] * u[k][c] + f.m[k][c] * w[k][c] end end
T.check(P > 0 and math.abs(P - direct) <= 1e-12 * P, "power = sum g.u + m.w > 0")
T.check(math.abs(pp.force + pp.torque - P) <= 1e-14 * P, "power parts add up")

-- flow at points: at the nodes it is the nodes' velocity
local pos = rod:positions()
local uf, wf = sim:flow { pos[1], pos[50], { 0, 5, 5 } }
T.check(#uf == 3 and #wf == 3, "one u and one omega per point")
for c = 1, 3 do
  T.close(uf[2][c], u[50][c], 1e-12 * maxabs3(u), "flow at node 50 = its velocity")
  T.close(wf[1][c], w[1][c], 1e-12 * maxabs3(w), "angular flow at node 1 = its angular velocity")
end
-- ... also at a motor-driven clamp: the reactions load the fluid too
do
  local spun = rodlab.rod { n = 20, ds = 0.1 }
  spun:intrinsic { 1, 0, 0.5 }
  spun:clamp { node = 1, rotate = { axis = { 0, 0, 1 }, rate = 1000 } }
  local s2 = rodlab.sim { rods = { spun }, mu = 8.9e-8, eps = 0.5, dt = 1e-7 }
  s2:step(50)
  local p2, u2, w2 = spun:positions(), s2:velocities(), s2:angular_velocities()
  local uf2, wf2 = s2:flow(p2)
  local du, dw = 0, 0
  for k = 1, #p2 do
    for c = 1, 3 do
      du, dw = math.max(du, math.abs(uf2[k][c] - u2[k][c])), math.max(dw, math.abs(wf2[k][c] - w2[k][c]))
    end
  end
  T.check(du <= 1e-12 * maxabs3(u2) and dw <= 1e-12 * maxabs3(w2),
    string.format("clamped: flow at the nodes = their velocities (%.3g, %.3g)", du / maxabs3(u2), dw / maxabs3(w2)))
  T.close(wf2[1][3], 1000, 1e-9, "clamped: the flow turns node 1 at the motor's rate", true)
  -- the parts with the reactions' flow add up to the total
  for _, which in ipairs { "velocities", "angular_velocities" } do
    local total, parts = s2[which](s2), s2[which](s2, { parts = true })
    local worst = 0
    for k = 1, #p2 do
      for c = 1, 3 do
        worst = math.max(worst, math.abs(parts.force[k][c] + parts.torque[k][c] + parts.reaction[k][c] - total[k][c]))
      end
    end
    T.check(worst <= 1e-12 * maxabs3(total), string.format("clamped: %s parts add up (%.3g)", which, worst))
    T.check(maxabs3(parts.reaction) > 0.1 * maxabs3(total), "clamped: the reactions' part matters")
  end
  -- rodlab.stokes_at from the recorded loads gives the same flow
  local f2, re = s2:forces(), s2:reactions()[1]
  local g, m = {}, {}
  for k = 1, #p2 do g[k], m[k] = f2.g[k], f2.m[k] end
  local nodes = { table.unpack(p2) }
  nodes[#nodes + 1], g[#g + 1], m[#m + 1] = p2[1], re.force, re.torque
  local us = rodlab.stokes_at { points = p2, nodes = nodes, forces = g, torques = m, mu = 8.9e-8, eps = 0.5 }
  local ds = 0
  for k = 1, #p2 do for c = 1, 3 do ds = math.max(ds, math.abs(us[k][c] - u2[k][c])) end end
  T.check(ds <= 1e-12 * maxabs3(u2), "stokes_at of the forces and the reaction = the velocities: " .. ds)
end
err(function() rodlab.stokes_at { points = {}, nodes = { { 0, 0, 0 } }, forces = {}, torques = { { 0, 0, 0 } },
  mu = 1, eps = 1 } end, "'forces' has 0 entries, 'nodes' 1")
err(function() rodlab.stokes_at { points = {}, nodes = {}, forces = {}, torques = {}, mu = 1, eps = 1, ep = 2 } end,
  "unknown key 'ep'")
err(function() rodlab.stokes_at { points = {}, nodes = {}, forces = {}, torques = {}, mu = 1, eps = -1 } end,
  "'eps' must be positive")
err(function() sim:flow { { 0, 0 } } end, "points[1] must be {x, y, z}")
err(function() sim:flow { { 0, 0, 0 }, { 0, 0 / 0, 0 } } end, "points[2] must be {x, y, z}")
err(function() sim:flow(3) end, "points must be a table")

-- mobility: the thesis' eps/ds = 5 gives a condition near 3e7 on the straight start
local fresh = rodlab.sim { rods = { rodlab.rod { n = 100, ds = 0.1 } }, mu = 8.9e-8, eps = 0.5, dt = 1e-7 }
local mob = fresh:mobility()
T.check(mob.condition > 1e7 and mob.condition < 1e8 and mob.min > 0, "mobility condition 1e7..1e8: " .. mob.condition)
T.close(mob.condition, mob.max / mob.min, 1e-12, "condition = max/min", true)

-- units: labels, water, conversions (the examples of docs/lua-api.md)
local U = rodlab.units
T.check(U.systems[1] == "thesis" and U.systems[2] == "pN-um-s", "two systems")
T.check(U.thesis.label.energy == "dag um^2 s^-2" and U["pN-um-s"].label.energy == "pN um", "energy labels")
T.close(U.thesis.si.energy, 1e-14, 1e-15, "thesis energy unit = 10 fJ", true)
T.close(U.thesis.si.force, 1e-8, 1e-15, "thesis force unit = 10 nN", true)
T.close(U.convert(3.5e-3, "bending_modulus", "thesis", "pN-um-s"), 35, 1e-14, "a = 35 pN um^2", true)
T.close(U.convert(1e-2, "energy", "thesis", "pN-um-s"), 100, 1e-14, "1e-2 thesis = 100 pN um", true)
T.check(U.convert(0.5, "length", "thesis", "pN-um-s") == 0.5, "lengths do not change")
T.close(U["pN-um-s"].water, 8.9e-4, 1e-15, "water in Pa s", true)
T.close(U.thesis.water, 8.9e-8, 1e-14, "water in thesis units", true)
err(function() U.convert(1, "energie", "thesis", "pN-um-s") end, "unknown quantity 'energie'")
err(function() U.convert(1, "energy", "SI", "pN-um-s") end, "got 'SI'")

-- the same physics in pN-um-s: the run is identical up to the 1e4 of every mass
local function run_in(units, scale)
  local r = rodlab.rod { n = 30, ds = 0.1 }
  r:moduli { a1 = 3.5e-3 * scale, a2 = 3.5e-3 * scale, a3 = 3.5e-3 * scale, b1 = 0.8 * scale,
             b2 = 0.8 * scale, b3 = 0.8 * scale }
  r:intrinsic { 1, 0, math.pi / 2 }
  local s = rodlab.sim { rods = { r }, mu = 8.9e-8 * scale, eps = 0.5, dt = 1e-7, units = units }
  T.check(#s:warnings() == 0, units .. ": no warning for consistent numbers: " .. table.concat(s:warnings(), "; "))
  s:step(200)
  return r:positions()[30], s:energy().total
end
local xa, ea = run_in("thesis", 1)
local xb, eb = run_in("pN-um-s", 1e4)
T.close(eb / ea, 1e4, 1e-10, "energies scale by 1e4", true)
for c = 1, 3 do T.close(xb[c], xa[c], 1e-10, "positions are the same in both systems") end

-- the variational torque: the same g, other m, and dE/dt = -P along the flow
local vr = rodlab.rod { n = 40, ds = 0.1 }
vr:intrinsic { 1, 0, math.pi / 2 }
local vs = rodlab.sim { rods = { vr }, mu = 8.9e-8, eps = 0.5, dt = 1e-7, torque = "variational" }
T.check(vs.torque == "variational", "sim.torque")
vs:step(300)
-- E of rod r's state moved by h along (u, omega): X + h u, frames turned by
-- h omega with Rodrigues' formula (as M20)
local function energy_after(r, h, uu, ww)
  local x, d = r:positions(), r:frames()
  local pts, frs = {}, {}
  for k = 1, r.n do
    pts[k] = { x[k][1] + h * uu[k][1], x[k][2] + h * uu[k][2], x[k][3] + h * uu[k][3] }
    local wv = { h * ww[k][1], h * ww[k][2], h * ww[k][3] }
    local th = math.sqrt(wv[1] ^ 2 + wv[2] ^ 2 + wv[3] ^ 2)
    local n = th > 0 and { wv[1] / th, wv[2] / th, wv[3] / th } or { 0, 0, 0 }
    local fr = {}
    for i = 1, 3 do
      local v = d[k][i]
      local nxv = { n[2] * v[3] - n[3] * v[2], n[3] * v[1] - n[1] * v[3], n[1] * v[2] - n[2] * v[1] }
      local nv = n[1] * v[1] + n[2] * v[2] + n[3] * v[3]
      fr[i] = {}
      for c = 1, 3 do fr[i][c] = v[c] * math.cos(th) + nxv[c] * math.sin(th) + n[c] * nv * (1 - math.cos(th)) end
    end
    frs[k] = fr
  end
  local moved = rodlab.rod { ds = r.ds, points = pts, frames = frs }
  moved:intrinsic { 1, 0, math.pi / 2 }
  return moved:energy().total
end
-- |dE/dt + P| / P along a sim's own flow (central difference, h = 1e-9 s)
local function power_gap(s, r)
  local uu, ww = s:velocities(), s:angular_velocities()
  local h = 1e-9
  local dEdt = (energy_after(r, h, uu, ww) - energy_after(r, -h, uu, ww)) / (2 * h)
  return math.abs(dEdt + s:power()) / s:power()
end
local tr = rodlab.rod { ds = 0.1, points = vr:positions(), frames = vr:frames() }:intrinsic { 1, 0, math.pi / 2 }
local ts = rodlab.sim { rods = { tr }, mu = 8.9e-8, eps = 0.5, dt = 1e-7 }
local gap_v, gap_t = power_gap(vs, vr), power_gap(ts, tr)
T.check(gap_v < 1e-6, string.format("variational torque: dE/dt = -P (gap %.3g)", gap_v))
T.check(gap_t > 1e-5, string.format("thesis' torque: dE/dt misses -P (gap %.3g)", gap_t))
local tg, vg = ts:forces(), vs:forces()
T.check(tg.g[7][2] == vg.g[7][2], "g is the same with either torque")
T.check(tg.m[7][2] ~= vg.m[7][2], "m differs")
err(function() rodlab.sim { rods = { rodlab.rod { n = 5, ds = 0.1 } }, mu = 1, eps = 0.5, dt = 1, torque = "exact" } end,
  "'torque' must be \"thesis\" or \"variational\", got 'exact'")
err(function() rodlab.sim { rods = { rodlab.rod { n = 5, ds = 0.1 } }, mu = 1, eps = 0.5, dt = 1, units = "SI" } end,
  "'units' must be \"thesis\" or \"pN-um-s\", got 'SI'")

-- warnings: Sim 8 (eps = the helix radius 0.5) fires and names the doc and figure
local w8 = rodlab.rod { n = 100, ds = 0.1 }
w8:intrinsic(rodlab.wave.helical { kappa = 1.2245, tau = 0.9745, sigma = 2e4 })
local s8 = rodlab.sim { rods = { w8 }, mu = 8.9e-8, eps = 0.5, dt = 1e-7, warnings = false }
local msgs = table.concat(s8:warnings(), "\n")
T.check(#s8:warnings() == 1 and msgs:find("radius 0.5", 1, true) and msgs:find("docs/PHYSICS.md", 1, true)
        and msgs:find("physics_swim_eps.png", 1, true), "Sim 8 warns about eps vs the helix radius: " .. msgs)
local fine = rodlab.sim { rods = { rodlab.rod { n = 100, ds = 0.05 } }, mu = 8.9e-8, eps = 0.5, dt = 1e-7, warnings = false }
T.check(#fine:warnings() == 1 and fine:warnings()[1]:find("eps/ds = 10", 1, true), "eps/ds = 10 warns")
local beads = rodlab.sim { rods = { rodlab.rod { n = 100, ds = 0.1 } }, mu = 8.9e-8, eps = 0.05, dt = 1e-9, warnings = false }
T.check(#beads:warnings() == 1 and beads:warnings()[1]:find("eps/ds = 0.5", 1, true), "eps/ds = 0.5 warns")
local slip = rodlab.sim { rods = { rodlab.rod { n = 100, ds = 0.1 } }, mu = 8.9e-8, eps = 0.5, dt = 1e-7,
                          units = "pN-um-s", warnings = false }
T.check(#slip:warnings() == 2, "pN-um-s with thesis numbers: mu and the default moduli warn")

-- HDF5: the units of the system, and the records asked for
local out = os.tmpname()
local r2 = rodlab.rod { n = 12, ds = 0.1 }
r2:intrinsic { 1, 0, math.pi / 2 }
local s2 = rodlab.sim { rods = { r2 }, mu = 8.9e-4, eps = 0.5, dt = 1e-7, units = "pN-um-s", torque = "variational",
                        warnings = false }
s2:run { steps = 20, output = out, every = 10, overwrite = true, record = { "parts", "forces" } }
local file = rodlab.open(out)
local root = file:attrs("/")
T.check(root.units == "pN-um-s" and root.mu_units == "pN s um^-2" and root.torque == "variational", "root units")
T.check(file:attrs("/rod1").a_units == "pN um^2" and file:attrs("/energy/total").units == "pN um", "pN labels")
T.check(file:attrs("/rod1/forces").units == "pN" and file:attrs("/rod1/torques").units == "pN um"
        and file:attrs("/power/total").units == "pN um/s", "force, torque, power labels")
local vel, vf, vt = file:read("/rod1/velocities"), file:read("/rod1/velocities_force"), file:read("/rod1/velocities_torque")
T.check(#vel == 3 and #vf == 3 and #vt == 3, "one record each at steps 0, 10, 20")
local worst, scale = 0, maxabs3(vel[3])
for k = 1, 12 do for c = 1, 3 do worst = math.max(worst, math.abs(vf[3][k][c] + vt[3][k][c] - vel[3][k][c])) end end
T.check(worst <= 1e-13 * scale, "recorded parts add up")
local pw = file:read("/power/total")
local pf, pt = file:read("/power/force"), file:read("/power/torque")
T.close(pf[3] + pt[3], pw[3], 1e-14 * pw[3], "recorded power parts add up")
T.check(file:read("/rod1/angular_velocities")[1][1][1] ~= nil, "angular velocities recorded")
file:close()
os.remove(out)
os.remove((out:gsub("%.h5$", "")) .. ".xdmf")
err(function() s2:run { steps = 1, record = { "parts" } } end, "'record' needs 'output'")
err(function() s2:run { steps = 1, output = out, overwrite = true, record = { "velocity" } } end,
  "record[1] must be \"parts\" or \"forces\", got string 'velocity'")
err(function() s2:run { steps = 1, output = out, overwrite = true, record = "parts" } end, "'record' must be a list")
os.remove(out)
os.remove(out .. ".xdmf")


-- rod:clamp inside a motor function (or rod:load inside a load function)
-- is refused: it would move the loads being evaluated (a use after free)
do
  local r = rodlab.rod { n = 8, ds = 0.1 }
  r:clamp { node = 1, rotate = { axis = { 0, 0, 1 }, rate = function(t)
    r:clamp { node = 5 }
    return 1000
  end } }
  local s = rodlab.sim { rods = { r }, mu = 8.9e-8, eps = 0.5, dt = 1e-7 }
  err(function() s:step(1) end, "cannot clamp a node while the rod's loads are being evaluated")
  T.check(#r:clamps() == 1 and s.steps == 0, "no clamp added, no step taken")
end

T.report()
