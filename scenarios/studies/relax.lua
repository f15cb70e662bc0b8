-- Resolution study of thesis Section 4.1 (Table 4.3's standard case: a free
-- straight rod, Omega = (1, 0, pi/2) um^-1, Table 4.2's moduli, mu = 8.9e-8
-- dag um^-1 s^-1, L = 9.9 um), results in docs/PHYSICS.md:
--   dt     Delta t = 1e-7 ... 6.25e-9 s at n = 100, eps = 0.5 um: observed order;
--   ds     Delta s = 0.3 ... 0.0375 um (n = 34 ... 265) at fixed eps = 0.5;
--   ratio  the same Delta s at fixed eps/Delta s = 5 (eps = 1.5 ... 0.1875);
--   eps    eps = 1 ... 0.03125 um at fixed Delta s = 0.1 (n = 100).
-- Measured: the time E crosses 1e-2 and 1e-4 (thesis energy units, 10 fJ),
-- the thesis' step count (completed + 1), the shape at t = 2e-4 s (its
-- distance to the finest run's at the arc lengths 0, 0.3, ..., 9.9 um),
-- and, for the ds, ratio and eps ladders, the condition number of the
-- mobility of the straight start (sim:mobility). Delta t follows the
-- springs' stability bound (M33), dt ~ ds eps, as a power-of-two fraction
-- of 1e-7 s.
-- Each study writes outdir/relax_<study>.md, .dat and .png; the three
-- ladders together also outdir/condition.png. About 8 minutes in all on
-- this 2-core machine (quick=true: seconds, for the tests).
--   rodlab run scenarios/studies/relax.lua study=dt,eps outdir=runs/studies
local here = debug.getinfo(1, "S").source:match("^@(.*/)") or ""
local lib = dofile(here .. "lib.lua")

local P = lib.params { study = "dt,ds,ratio,eps", outdir = "runs/studies", quick = false,
                       torque = "thesis" }
local studies = {}
for s in P.study:gmatch("[^,]+") do studies[#studies + 1] = s end
local opts = { torque = P.torque, stops = P.quick and { 1e-2 } or { 1e-2, 1e-4 } }
local tag = P.torque == "thesis" and "" or "_" .. P.torque
local result = { studies = {} }

local function condition(n, eps)
  if P.quick then return nil end
  local rod = rodlab.rod { n = n, ds = lib.L / (n - 1) }
  local sim = rodlab.sim { rods = { rod }, mu = 8.9e-8, eps = eps, dt = 1e-7, warnings = false }
  local c = sim:mobility().condition
  return c < math.huge and c or "> 1e15"
end

-- Runs of one ladder; each row gets its differences to a reference run:
-- the next finer one (successive = true) or the last (finest).
local function ladder(list, successive)
  local rows = {}
  for i, c in ipairs(list) do
    local r = lib.relax(c.n, c.eps, c.dt, opts)
    r.ratio, r.thesis_steps = c.eps / r.ds, r.steps2 and r.steps2 + 1
    r.t1, r.t2 = r.t_cross[1], r.t_cross[2]
    r.cond = c.cond and condition(c.n, c.eps)
    rows[i] = r
    print(string.format("n = %d, ds = %.4g, eps = %g, dt = %g: t(1e-2) = %s s, t(1e-4) = %s s%s, %.1f s",
      r.n, r.ds, r.eps, r.dt, lib.fmt(r.t1, "%.6g"), lib.fmt(r.t2, "%.6g"),
      r.error and (" (" .. r.error .. ")") or "", r.wall))
  end
  for i, r in ipairs(rows) do
    local ref = successive and rows[i + 1] or rows[#rows]
    if not ref or ref == r then break end
    r.shape_err = (r.shape and ref.shape) and lib.max_distance(r.shape, ref.shape) or nil
    r.d1 = (r.t1 and ref.t1) and math.abs(r.t1 - ref.t1) or nil
    r.d2 = (r.t2 and ref.t2) and math.abs(r.t2 - ref.t2) or nil
  end
  return rows
end

-- The measured columns; ref names the reference of the differences.
local function columns(first, ref)
  local c = {}
  for _, x in ipairs(first) do c[#c + 1] = x end
  for _, x in ipairs {
    { key = "thesis_steps", head = "steps to 1e-2 (completed + 1)", fmt = "%d" },
    { key = "t1", head = "t(E ≤ 1e-2) (s)", fmt = "%.7g" },
    { key = "d1", head = "\\|Δ\\| to " .. ref, fmt = "%.2e" },
    { key = "t2", head = "t(E ≤ 1e-4) (s)", fmt = "%.7g" },
    { key = "d2", head = "\\|Δ\\| to " .. ref, fmt = "%.2e" },
    { key = "e_shape", head = "E(2e-4 s)", fmt = "%.5g" },
    { key = "shape_err", head = "shape at 2e-4 s: max distance to " .. ref .. " (µm)", fmt = "%.2e" },
  } do
    if ref ~= "" or (x.key ~= "d1" and x.key ~= "d2" and x.key ~= "shape_err") then c[#c + 1] = x end
  end
  return c
end

local ns = P.quick and { 34, 67 } or { 34, 67, 100, 133, 265 }
local all_cond = {}
for _, study in ipairs(studies) do
  local list, rows, cols, notes, plot
  if study == "dt" then
    list = {}
    local n = P.quick and 34 or 100
    for j = 0, P.quick and 2 or 4 do list[#list + 1] = { n = n, eps = 0.5, dt = 1e-7 / 2 ^ j } end
    rows = ladder(list, true)
    for i = 1, #rows - 2 do
      rows[i].p1 = lib.order(rows[i].t1, rows[i + 1].t1, rows[i + 2].t1)
      rows[i].p2 = lib.order(rows[i].t2, rows[i + 1].t2, rows[i + 2].t2)
    end
    for i = 1, #rows - 2 do
      local a, b = rows[i].shape_err, rows[i + 1].shape_err
      rows[i].p_shape = (a and b and b > 0) and math.log(a / b) / math.log(2) or nil
    end
    cols = columns({ { key = "dt", head = "Δt (s)", fmt = "%g" } }, "Δt/2")
    cols[#cols + 1] = { key = "p1", head = "order of t(1e-2)", fmt = "%.3f" }
    cols[#cols + 1] = { key = "p2", head = "order of t(1e-4)", fmt = "%.3f" }
    cols[#cols + 1] = { key = "p_shape", head = "order of the shape", fmt = "%.3f" }
    notes = { string.format("n = %d, Δs = %.4g µm, ε = 0.5 µm. Order: log2 of the ratio of successive differences (Δt, Δt/2, Δt/4).", n, lib.L / (n - 1)) }
    plot = { x = 1, xlabel = "Δt (s)", title = "Table 4.3 relaxation: convergence in Δt (n = " .. n .. ", ε = 0.5 µm)" }
  elseif study == "ds" or study == "ratio" then
    list = {}
    for _, n in ipairs(ns) do
      local ds = lib.L / (n - 1)
      local eps = study == "ds" and 0.5 or 5 * ds
      list[#list + 1] = { n = n, eps = eps, dt = lib.stable_dt(ds, eps), cond = true }
    end
    rows = ladder(list)
    local at = rows[3] or rows[#rows] -- n = 100, the thesis' Delta s
    for _, r in ipairs(rows) do
      r.t1_rel = r.t1 and at.t1 and r.t1 / at.t1
      r.t2_rel = r.t2 and at.t2 and r.t2 / at.t2
    end
    cols = columns({ { key = "n", head = "n", fmt = "%d" }, { key = "ds", head = "Δs (µm)", fmt = "%.4g" },
                     { key = "eps", head = "ε (µm)", fmt = "%.4g" }, { key = "ratio", head = "ε/Δs", fmt = "%.3g" },
                     { key = "dt", head = "Δt (s)", fmt = "%g" }, { key = "cond", head = "mobility condition", fmt = "%.2e" } },
                   "finest")
    cols[#cols + 1] = { key = "t1_rel", head = "t(1e-2) / t(1e-2) at Δs = 0.1", fmt = "%.4f" }
    cols[#cols + 1] = { key = "t2_rel", head = "t(1e-4) / t(1e-4) at Δs = 0.1", fmt = "%.4f" }
    notes = { study == "ds" and "Fixed ε = 0.5 µm; L = 9.9 µm." or "Fixed ε/Δs = 5 (the thesis' 0.5/0.1); L = 9.9 µm." }
    plot = { x = 2, xlabel = "Δs (µm)", title = "Table 4.3 relaxation: Δs at " .. (study == "ds" and "fixed ε = 0.5 µm" or "fixed ε/Δs = 5") }
  elseif study == "eps" then
    list = {}
    for _, eps in ipairs(P.quick and { 0.5, 0.25 } or { 1, 0.5, 0.25, 0.125, 0.0625, 0.03125 }) do
      list[#list + 1] = { n = 100, eps = eps, dt = lib.stable_dt(0.1, eps), cond = true }
    end
    rows = ladder(list)
    cols = columns({ { key = "eps", head = "ε (µm)", fmt = "%.4g" }, { key = "ratio", head = "ε/Δs", fmt = "%.3g" },
                     { key = "dt", head = "Δt (s)", fmt = "%g" }, { key = "cond", head = "mobility condition", fmt = "%.2e" } },
                   "") -- eps changes the physics: no "finest" to compare with
    notes = { "Fixed Δs = 0.1 µm (n = 100). A smaller ε is a thinner rod: the times are physics, not error." }
    plot = { x = 1, xlabel = "ε (µm)", title = "Table 4.3 relaxation: ε at fixed Δs = 0.1 µm", times = true }
  else
    error("relax.lua: unknown study '" .. study .. "' (dt, ds, ratio, eps)", 0)
  end
  local id = "relax_" .. study .. tag
  lib.write_table(P.outdir, id, "Table 4.3 relaxation, " .. study .. (tag ~= "" and (", torque " .. P.torque) or ""),
    cols, rows, notes)
  local ci = {}
  for i, c in ipairs(cols) do ci[c.key] = i end
  if study == "ds" or study == "ratio" then
    lib.plot(P.outdir, id, { { x = plot.x, y = ci.t1_rel, title = "t(E ≤ 1e-2), relative to Δs = 0.1" },
                              { x = plot.x, y = ci.t2_rel, title = "t(E ≤ 1e-4), relative to Δs = 0.1" },
                              { x = plot.x, y = ci.shape_err, y2 = true, title = "shape at t = 2e-4 s: distance to the finest run (µm, right)" } },
      { xlabel = plot.xlabel, ylabel = "time to the energy, relative to the thesis' Δs = 0.1", logy = study == "ratio",
        key = "below",
        y2label = "shape difference (µm)", title = plot.title })
  elseif plot.times then
    lib.plot(P.outdir, id, { { x = plot.x, y = ci.t1, title = "t(E ≤ 1e-2)" },
                              { x = plot.x, y = ci.t2, title = "t(E ≤ 1e-4)" } },
      { xlabel = plot.xlabel, ylabel = "time (s)", title = plot.title })
  else
    local ref = study == "dt" and "the run at Δt/2" or "the finest run"
    lib.plot(P.outdir, id, { { x = plot.x, y = ci.d1, title = "|Δ t(E ≤ 1e-2)| (s)" },
                              { x = plot.x, y = ci.d2, title = "|Δ t(E ≤ 1e-4)| (s)" },
                              { x = plot.x, y = ci.shape_err, title = "shape at t = 2e-4 s (µm)" } },
      { xlabel = plot.xlabel, ylabel = "difference to " .. ref, title = plot.title })
  end
  for _, r in ipairs(rows) do
    if type(r.cond) == "number" then all_cond[#all_cond + 1] = { ratio = r.ratio, cond = r.cond, family = study, n = r.n, eps = r.eps } end
  end
  result.studies[study] = rows
end

if #all_cond > 0 and P.outdir ~= "" then
  table.sort(all_cond, function(a, b) return a.ratio < b.ratio end)
  lib.write_table(P.outdir, "condition", "Mobility condition number of the straight rod (L = 9.9 µm) against ε/Δs",
    { { key = "ratio", head = "ε/Δs", fmt = "%.3g" }, { key = "cond", head = "condition", fmt = "%.2e" },
      { key = "family", head = "ladder" }, { key = "n", head = "n", fmt = "%d" }, { key = "eps", head = "ε (µm)", fmt = "%.4g" } },
    all_cond)
  -- the fit cond ~ C exp(pi eps/ds) over eps/ds >= 2: geometric mean of C
  local sum, cnt = 0, 0
  for _, c in ipairs(all_cond) do
    if c.ratio >= 2 then sum, cnt = sum + math.log(c.cond) - math.pi * c.ratio, cnt + 1 end
  end
  local C = cnt > 0 and math.exp(sum / cnt) or 1
  result.condition_fit = C
  print(string.format("condition ~ %.3g exp(pi eps/ds) over eps/ds >= 2", C))
  lib.plot(P.outdir, "condition", { { x = 1, y = 2, title = "straight rod, every ladder" } },
    { xlabel = "ε/Δs", ylabel = "condition number of the mobility (M48)", logx = false,
      title = "Sub-ε modes: the mobility's condition number against ε/Δs",
      curves = { { string.format("%.4g*exp(pi*x)", C), string.format("%.2g exp(π ε/Δs)", C) } } })
end
result.files = lib.files
return result
