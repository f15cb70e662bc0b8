-- What the variational torque (docs/model.md M47, rodlab.sim{ torque =
-- "variational" }) changes against the thesis' torque (M8), results in
-- docs/PHYSICS.md "The variational torque":
--   counts   the 16 distinct runs of Tables 4.3-4.6 (n = 100, ds = 0.1 um,
--            eps = 0.5 um, dt = 1e-7 s): steps to E <= 1e-2 (completed + 1);
--   budget   the energy budget of the Table 4.3 standard case at dt = 1e-7
--            and 5e-8 s: E(0) - E(end) against the work sum dt P_n of the
--            power P = sum(g.u + m.w) (M49), relative; forward Euler leaves
--            an O(dt) gap, the thesis' torque one that does not shrink;
--   swim     Sim 8's swimming speed (as scenarios/studies/swim.lua).
-- Writes outdir/torque_counts.md, torque_budget.md, torque_swim.md and
-- torque_budget.png. Under a minute (quick=true: seconds).
--   rodlab run scenarios/studies/torque.lua outdir=runs/studies
local here = debug.getinfo(1, "S").source:match("^@(.*/)") or ""
local lib = dofile(here .. "lib.lua")

local P = lib.params { outdir = "runs/studies", quick = false, study = "counts,budget,swim" }
local want = {}
for s in P.study:gmatch("[^,]+") do want[s] = true end
local result = {}

if want.counts then
  local base = { a1 = 3.5e-3, a2 = 3.5e-3, a3 = 3.5e-3, b1 = 0.8, b2 = 0.8, b3 = 0.8 }
  local tables = {
    { "4.3", { "a1", "a2" }, 1e-3, { 1.5, 3.5, 5.5, 9.5, 11.5 }, { 4597, 5406, 5684, 5912, 6246 } },
    { "4.4", { "a3" }, 1e-3, { 1.5, 5.5, 25.5, 27.5, 35.5, 37.5 }, { 8217, 4214, 1836, 1878, 2214, 2071 } },
    { "4.5", { "b1", "b2" }, 1, { 0.4, 1.2 }, { 5398, 5410 } },
    { "4.6", { "b3" }, 1, { 0.4, 1.2 }, { 5414, 5403 } },
  }
  if P.quick then tables = { { "4.3", { "a1", "a2" }, 1e-3, { 3.5 }, { 5406 } } } end
  local rows = {}
  for _, tb in ipairs(tables) do
    for i, v in ipairs(tb[4]) do
      local mod = {}
      for k, x in pairs(base) do mod[k] = x end
      for _, key in ipairs(tb[2]) do mod[key] = v * tb[3] end
      local r = { table = tb[1], label = table.concat(tb[2], " = ") .. " = " .. v * tb[3], published = tb[5][i] }
      for _, torque in ipairs { "thesis", "variational" } do
        local x = lib.relax(P.quick and 34 or 100, 0.5, 1e-7, { moduli = mod, torque = torque, stops = { 1e-2 }, t_shape = 0 })
        r[torque] = x.steps2 and x.steps2 + 1
      end
      r.change = (r.thesis and r.variational) and (r.variational - r.thesis) / r.thesis or nil
      rows[#rows + 1] = r
      print(string.format("Table %s %s: thesis torque %s, variational %s", r.table, r.label,
        lib.fmt(r.thesis, "%d"), lib.fmt(r.variational, "%d")))
    end
  end
  lib.write_table(P.outdir, "torque_counts", "Tables 4.3-4.6 with the thesis' and the variational torque",
    { { key = "table", head = "table" }, { key = "label", head = "run" },
      { key = "published", head = "thesis", fmt = "%d" }, { key = "thesis", head = "ours, thesis' torque (M8)", fmt = "%d" },
      { key = "variational", head = "ours, variational torque (M47)", fmt = "%d" },
      { key = "change", head = "change", fmt = "%+.2e" } }, rows,
    { "Steps to E ≤ 1e-2 (completed + 1); n = 100, Δs = 0.1 µm, ε = 0.5 µm, Δt = 1e-7 s. The standard case (5406) is in every table; it is listed once, with Table 4.3." })
  result.counts = rows
end

if want.budget then
  local rows = {}
  for _, dt in ipairs(P.quick and { 1e-7 } or { 1e-7, 5e-8, 2.5e-8 }) do
    local r = { dt = dt }
    for _, torque in ipairs { "thesis", "variational" } do
      local x = lib.relax(P.quick and 34 or 100, 0.5, dt, { torque = torque, stops = { 1e-2 }, t_shape = 0, power = true })
      r[torque] = x.budget
    end
    rows[#rows + 1] = r
    print(string.format("dt = %g: budget gap %.3e (thesis' torque), %.3e (variational)", dt, r.thesis, r.variational))
  end
  lib.write_table(P.outdir, "torque_budget", "Energy budget of the Table 4.3 relaxation: (E(0) − E(end) − Σ Δt P) / (E(0) − E(end))",
    { { key = "dt", head = "Δt (s)", fmt = "%g" }, { key = "thesis", head = "thesis' torque (M8)", fmt = "%+.3e" },
      { key = "variational", head = "variational torque (M47)", fmt = "%+.3e" } }, rows,
    { "Until E ≤ 1e-2; n = 100, ε = 0.5 µm. P is taken on the state before each step (forward Euler), so an O(Δt) gap remains with either torque." })
  lib.plot(P.outdir, "torque_budget", { { x = 1, y = 2, title = "thesis' torque (M8)", abs = true },
                                         { x = 1, y = 3, title = "variational torque (M47)", abs = true } },
    { xlabel = "Δt (s)", ylabel = "|relative gap of the energy budget|", title = "Energy budget of the Table 4.3 relaxation" })
  result.budget = rows
end

if want.swim then
  local rows = {}
  local o = P.quick and { from = 1, to = 2 } or { from = 20, to = 24 }
  for _, torque in ipairs { "thesis", "variational" } do
    o.torque = torque
    local r = lib.swim(P.quick and 34 or 100, 0.5, 1e-7, o)
    r.torque = torque
    rows[#rows + 1] = r
    print(string.format("Sim 8, %s torque: v centroid %.5g um/s (forces %.5g, torques %.5g)", torque, r.vc, r.vf, r.vt))
  end
  lib.write_table(P.outdir, "torque_swim", "Sim 8 with the thesis' and the variational torque",
    { { key = "torque", head = "torque" }, { key = "v1", head = "v node 1 (µm/s)", fmt = "%.5g" },
      { key = "vc", head = "v centroid (µm/s)", fmt = "%.5g" }, { key = "vf", head = "from forces (µm/s)", fmt = "%.5g" },
      { key = "vt", head = "from torques (µm/s)", fmt = "%.5g" }, { key = "e_mean", head = "mean E", fmt = "%.4g" } }, rows,
    { "n = 100, Δs = 0.1 µm, ε = 0.5 µm, Δt = 1e-7 s; periods 20-24." })
  result.swim = rows
end
result.files = lib.files
return result
