-- The reproduction report: runs the thesis scenarios in this process
-- (rodlab.scenario; Tables 4.3-4.6 are sweeps, run afresh, whose results
-- tables give their rows), compares every row with the thesis (rodlab.published),
-- settles the readings with the runs' own numbers, draws the figures, and
-- writes docs/REPRODUCTION.md. Nothing here is a result: every number in
-- the output comes from a run made by this call, or from rodlab.published.
-- The readings are computed as data (the *_reading functions) and then
-- written as prose; a scenario that fails is shown as failed, and the
-- report goes on without it.
local rodlab = require("rodlab")
local scenario = require("rodlab.scenario")
local analysis = require("rodlab.analysis")
local helix = require("rodlab.helix")
local thesis = require("rodlab.thesis")
local plot = require("rodlab.plot")
local published = require("rodlab.published")

local report = {}

-- The thesis' units (decagram, um, s): energies in dag um^2 s^-2 = 10 fJ,
-- which the thesis labels fJ.
local U = thesis.units

-- Table 4.4's entry that does not reproduce (a3 = 35.5e-3 dag um^3 s^-2), and
-- Table 4.3's column of the standard set (a1 = a2 = 3.5e-3).
local ODD_A3, STANDARD_A = 35.5, 3.5

-- What to run. quick: the short runs CI can afford; full: everything but the
-- two 2e6-step runs unless long is set. Each job: scenario, overrides,
-- and, for jobs left out, the steps they need. The table sweeps never
-- resume: a report recomputes every case.
local function jobs(mode)
  local quick = mode == "quick"
  local tables = { every = 100, resume = false }
  return {
    { "table_4_3", tables }, { "table_4_4", tables }, { "table_4_5", tables }, { "table_4_6", tables },
    { "wave_free", { sims = "1,6,7", t_end = quick and 0.004 or 0.01, tag = "" }, key = "wave_mu8" },
    { "wave_free", { sims = "1,6,7", t_end = quick and 0.004 or 0.01, mu_base = 8.9e-7, tag = "_mu7" },
      key = "wave_mu7" },
    { "wave_free", { sims = quick and "8" or "2,3,4,5,8,10", t_end = quick and 0.004 or 0.01 }, key = "wave_rest" },
    { "wave_free", { sims = "8", t_end = quick and 0.004 or 0.01, rh_by = "4.13", tag = "_rp" },
      key = "wave_rp" },
    { "tether_straight", { cases = quick and "3" or "1,2,3", t_end = quick and 0.002 or 0.01 }, key = "tether150" },
    { "tether_straight", { cases = "3", readings = "a8", t_end = 0.002 }, key = "tether150_a8" },
    { "tether_straight", { n = 250, cases = "1,2,3", t_end = 0.01 }, key = "tether250", skip = quick,
      steps = 6 * 1e5, n = 250 },
    { "tether_helix", { t_end = 0.01 }, skip = quick, steps = 6 * 1e5, n = 150 },
    { "curvature_only", { t_end = quick and 0.0005 or 0.002 } },
    { "curvature_contact", { t_end = quick and 0.0005 or 0.002 } },
    { "wave_viscous", { t_end = quick and 0.002 or 0.02 } },
    { "wave_tethered", { sims = "11,12,13,16", t_end = quick and 0.002 or 0.01 }, key = "wave_teth" },
    { "wave_tethered", { sims = "15", t_end15 = 0.1 }, key = "wave_teth15", skip = quick,
      steps = 2 * 1e6, n = 100 },
    { "wave_free", { sims = "9" }, key = "sim9", skip = mode ~= "long", steps = 2e6, n = 100,
      what = "Sim 9 (sigma = -1000, t = 0.2 s)" },
    { "wave_tethered", { sims = "14" }, key = "sim14", skip = mode ~= "long", steps = 2 * 2e6, n = 100,
      what = "Sim 14 (sigma = 1e4, t = 0.2 s, both readings)" },
  }
end

-- The order of the report's sections, by job key (other jobs follow).
local SECTIONS = { "table_4_3", "table_4_4", "table_4_5", "table_4_6", "tether150", "tether150_a8", "tether250",
                   "tether_helix",
                   "curvature_only", "curvature_contact", "wave_mu8", "wave_mu7", "wave_rest", "wave_rp", "sim9", "wave_viscous",
                   "wave_teth", "wave_teth15", "sim14" }

local function fmt(v)
  if v == nil then return "-" end
  if type(v) ~= "number" then return tostring(v) end
  if v == math.floor(v) and math.abs(v) < 1e7 then return string.format("%d", v) end
  return string.format("%.4g", v)
end

-- A published number as the thesis prints it: the fewest digits that give
-- it back, small numbers as 3.2239e-4.
local function as_printed(v)
  local form = (v ~= 0 and math.abs(v) < 1e-3) and "e" or "g"
  for digits = 1, 17 do
    local s = string.format("%." .. (form == "e" and digits - 1 or digits) .. form, v)
    if tonumber(s) == v then return (s:gsub("e([-+])0*(%d)", "e%1%2"):gsub("e%+", "e")) end
  end
  return tostring(v)
end

-- Verdict of one row: compare "exact", "sig", "rel:x" or "none" (qualitative).
local function verdict(row)
  if row.ours == nil then return "not obtained", "" end
  if row.thesis == nil or row.compare == "none" then return "qualitative", "" end
  if type(row.thesis) ~= "number" or type(row.ours) ~= "number" then
    return row.thesis == row.ours and "reproduced" or "differs", ""
  end
  local rd = analysis.reldiff(row.ours, row.thesis)
  local rds = string.format("%+.2g%%", 100 * rd)
  if row.compare == "exact" then return row.ours == row.thesis and "reproduced" or "differs", rds end
  if row.compare == "sig" then
    -- equal when ours is rounded to the significant digits the thesis printed
    local digits = #(string.format("%.10e", row.thesis):match("^%-?([%d.]+)e"):gsub("%.", ""):gsub("0+$", ""))
    local rounded = tonumber(string.format("%." .. math.max(digits - 1, 0) .. "e", row.ours))
    return rounded == tonumber(string.format("%." .. math.max(digits - 1, 0) .. "e", row.thesis))
      and "reproduced" or "differs", rds .. string.format(" (at the %d printed digits)", digits)
  end
  local tol = tonumber(tostring(row.compare):match("^rel:(.*)$"))
  if not tol then return "qualitative", rds end
  return math.abs(rd) <= tol and "reproduced" or "differs",
    rds .. string.format(" (tolerance %g%%)", 100 * tol)
end

-- The one renderer of comparison rows (thesis.row): a markdown table
-- appended through p. A row that differs shows its why, else `why`.
local function render_rows(p, rows, why)
  p("| case | quantity | thesis | printed in | ours | rel. diff | verdict | notes |")
  p("|---|---|---|---|---|---|---|---|")
  for _, row in ipairs(rows) do
    local v, rd = verdict(row)
    local reason = row.why or why
    if v == "differs" and reason then v = "differs: " .. reason end
    p(string.format("| %s | %s | %s | %s | %s | %s | %s | %s |", row.label, row.quantity, fmt(row.thesis),
      row.where or "", fmt(row.ours), rd, v, row.note or ""))
  end
end

local function find(runs, pred)
  for _, r in ipairs(runs or {}) do if pred(r) then return r end end
end

-- The runs of job `key`, or nil if it failed or did not run.
local function runs_of(R, key)
  return R[key] and R[key].runs
end

local function exists(path)
  local f <close> = io.open(path, "r")
  return f ~= nil
end

-- Per-step cost at n = 100 from the relaxation sweeps (their wall time
-- over their cases' steps), for the estimates of runs left out (the sum is
-- O(n^2)).
local function step_cost(R)
  local wall, steps = 0, 0
  for _, key in ipairs { "table_4_3", "table_4_4" } do
    if R[key] then
      wall = wall + R[key].wall
      for _, r in ipairs(R[key].runs) do
        if r.status == "done" then steps = steps + r.steps end
      end
    end
  end
  return steps > 0 and wall / steps or nil
end

-- The Section 4.1 parameters (the standard set, Omega, the stop criterion)
-- with `changes`.
local function section_4_1(changes)
  return thesis.with(thesis.with(thesis.standard, thesis.section_4_1), changes or {})
end

-- Table 4.4's odd entry: the values of a3 whose count matches the printed
-- one, by bisection on each monotone branch of steps(a3) that brackets it
-- (falling from 5.5e-3 to 25.5e-3, rising from 37.5e-3 to 80e-3), of
-- Table 4.4's relaxation without output files. Returns a list of a3 values
-- and the counts at the branch ends.
local function a3_for(target)
  local function steps(a3)
    return thesis.relax(section_4_1 { a3 = a3 }, "").thesis_steps
  end
  local found, ends = {}, {}
  for _, br in ipairs { { 5.5e-3, 25.5e-3 }, { 37.5e-3, 80e-3 } } do
    local lo, hi = br[1], br[2]
    local slo, shi = steps(lo), steps(hi)
    ends[#ends + 1] = { lo = lo, hi = hi, slo = slo, shi = shi }
    if (slo - target) * (shi - target) <= 0 then
      for _ = 1, 12 do
        local mid = 0.5 * (lo + hi)
        if (steps(mid) - target) * (slo - target) > 0 then lo = mid else hi = mid end
      end
      found[#found + 1] = 0.5 * (lo + hi)
    end
  end
  return found, ends
end

-- Crossings of the stop level by the total energy of the Section 4.1 run
-- with twist modulus a3, over `steps` steps, and the completed steps at the
-- first one: a non-monotone energy would make a different count.
local function crossings(a3, level, steps)
  local sim = thesis.free_rod(section_4_1 { a3 = a3 })
  local n, first, below = 0, nil, false
  sim:run { steps = steps, stop = function(x)
    local b = x:energy().total <= level
    if b ~= below then n, below = n + 1, b; first = first or x.steps end
    return false
  end }
  return n, first
end

-- Fig. 4.2/4.3: energy per third and end share over a relaxation to E <= 1e-4.
local function relax_series(figdir)
  local P = section_4_1()
  local sim, rod = thesis.free_rod(P)
  local lines = {}
  local t0 = thesis.now()
  sim:run { stop = function(s)
    local segs = rod:segment_energy(s.t)
    local th = analysis.thirds(segs)
    lines[#lines + 1] = string.format("%.9g %.6g %.6g %.6g %.6g %.6g %.6g %.6g %.6g %.6g %.6g %.6g",
      s.t, th[1].total, th[2].total, th[3].total, th[1].bend, th[2].bend, th[3].bend,
      th[1].twist, th[2].twist, th[3].twist, analysis.end_share(segs, "bend"),
      analysis.end_share(segs, "twist"))
    return s:energy().total <= 1e-4
  end, check_every = 100, steps = 200000 }
  local wall = thesis.now() - t0
  -- curves: { column, title, style }
  local function fig(name, ylabel, curves, log)
    for _, ext in ipairs { "png", "svg" } do
      local parts = {}
      for i, c in ipairs(curves) do
        parts[i] = string.format("$D using 1:%d with lines %s title %s", c[1], c[3], plot.quote(c[2]))
      end
      plot.gnuplot(figdir .. "/" .. name .. "." .. ext, { { name = "D", lines = lines } }, table.concat({
        "set xlabel 'time t (s)'", "set ylabel " .. plot.quote(ylabel), "set grid", "set key outside right",
        log and "set logscale y\nset format y '10^{%L}'" or "", "plot " .. table.concat(parts, ", ") }, "\n"))
    end
  end
  local size = (P.n - 1) // 3
  local curves = {}
  local colours = { "'#1b9e77'", "'#d95f02'", "'#7570b3'" }
  for j = 1, 3 do
    local seg = string.format("segments %d-%d", (j - 1) * size + 1, j == 3 and P.n - 1 or j * size)
    curves[#curves + 1] = { 1 + j, "total, " .. seg, "lw 2 dt 1 lc rgb " .. colours[j] }
    curves[#curves + 1] = { 4 + j, "bend, " .. seg, "lw 2 dt 2 lc rgb " .. colours[j] }
    curves[#curves + 1] = { 7 + j, "twist, " .. seg, "lw 2 dt 3 lc rgb " .. colours[j] }
  end
  fig("fig4_2_thirds", "energy per third (" .. plot.unit(U.energy) .. ")", curves, true)
  fig("fig4_3_end_share", "share held by the two end segments",
    { { 11, "bend", "lw 2 dt 1" }, { 12, "twist", "lw 2 dt 2" } })
  return { steps = sim.steps, t = sim.t, wall = wall, fit = helix.fit(rod:positions()) }
end

-- Figures from the runs' HDF5 files (those that exist): the cases of the
-- table sweeps in R, the other runs' in rundir. Returns the list of
-- { name =, caption = } drawn.
local function figures(figdir, rundir, R)
  local made = {}
  -- draw(out) draws one figure into out
  local function draw(name, caption, fn)
    for _, ext in ipairs { "png", "svg" } do
      local ok, err = pcall(fn, figdir .. "/" .. name .. "." .. ext)
      if not ok then
        io.stderr:write("report: figure " .. name .. ": " .. tostring(err) .. "\n")
        return
      end
    end
    made[#made + 1] = { name = name, caption = caption }
  end
  -- the figure of the run whose file is `path` (nil: none), if it exists
  local function try_path(kind, path, name, opts, caption)
    if path and exists(path) then
      draw(name, caption, function(out) return plot[kind](path, out, opts) end)
    end
  end
  -- the same of rundir/file.h5
  local function try(kind, file, name, opts, caption)
    try_path(kind, rundir .. "/" .. file .. ".h5", name, opts, caption)
  end
  -- Fig. 4.4: energy of each varied modulus, one plot per table and component
  for _, tb in ipairs { { "table_4_3", "a1 = a2 = %s e-3", "bend" }, { "table_4_4", "a3 = %s e-3", "twist" },
                        { "table_4_5", "b1 = b2 = %s", "shear" }, { "table_4_6", "b3 = %s", "stretch" } } do
    local id, label, component = tb[1], tb[2], tb[3]
    for _, what in ipairs { "total", component } do
      local files, labels = {}, {}
      for _, r in ipairs(runs_of(R, id) or {}) do
        if r.path and exists(r.path) then
          files[#files + 1], labels[#labels + 1] = r.path, string.format(label, tostring(r.value))
        end
      end
      if #files > 0 then
        draw("fig4_4_" .. id .. "_" .. what, "Fig. 4.4: " .. what .. " energy, " .. id:gsub("_", " "),
          function(out) return plot.compare(files, out, { what = what, labels = labels }) end)
      end
    end
  end
  local standard = find(runs_of(R, "table_4_3"), function(r) return r.value == STANDARD_A end)
  local std = standard and standard.path
  try_path("energy", std, "fig4_2_energy", nil, "Section 4.1 standard case: energy split vs time (Fig. 4.2 a)")
  try_path("shape", std, "fig4_1_shape", nil, "Section 4.1: shape at E <= 1e-2 " .. U.energy .. " with velocities (Fig. 4.1)")
  try("curvature", "tether_straight_n150_case2_b", "fig4_7_case2", nil, "Case 2, reading (b): curvature along the rod at t_end (Fig. 4.7)")
  try("curvature", "tether_straight_n150_case3_b", "fig4_7_case3", nil, "Case 3, reading (b): curvature along the rod (Fig. 4.7)")
  try("energy", "tether_straight_n150_case3_b", "fig4_6_case3_b", nil, "Case 3, reading (b): energy vs time (Fig. 4.6 c)")
  try("energy", "tether_straight_n150_case3_a", "fig4_6_case3_a", nil, "Case 3, reading (a): energy vs time")
  try("shape", "tether_straight_n150_case3_b", "fig4_5_case3", nil, "Case 3, reading (b): shape with velocities (Fig. 4.5 d)")
  try("curvature", "tether_straight_n250_case2_b", "fig4_11_case2", nil, "M = 250, Case 2 (b): curvature (Fig. 4.11)")
  try("nodes", "wave_free_sim1", "fig4_14_sim1_x", { axis = "x" }, "Sim 1: x of nodes 1, 50, 100 vs time (Fig. 4.14)")
  try("waveform", "wave_free_sim1", "fig4_14_sim1_wave", nil, "Sim 1: waveform x vs z")
  try("nodes", "wave_free_sim8", "fig4_20_sim8_z", { axis = "z" }, "Sim 8: z of nodes 1, 50, 100 vs time (Fig. 4.20)")
  try("shape", "wave_free_sim8", "fig4_20_sim8_shape", nil, "Sim 8: shape with velocities")
  try("energy", "wave_tethered_sim16_b", "fig4_27_sim16_energy", nil, "Sim 16, reading (b): energy vs time")
  try("waveform", "wave_tethered_sim13_b", "fig4_24_sim13_b", { times = { 0.01 } }, "Sim 13, reading (b): shape at t = 0.01 s")
  try("waveform", "wave_tethered_sim14_b", "fig4_25_sim14_b", { times = { 0.002, 0.1, 0.2 } }, "Sim 14, reading (b): shapes at t = 0.002, 0.1, 0.2 s")
  try("waveform", "wave_tethered_sim14_a", "fig4_25_sim14_a", { times = { 0.002, 0.1, 0.2 } }, "Sim 14, reading (a): shapes at t = 0.002, 0.1, 0.2 s")
  try("waveform", "wave_tethered_sim15_b", "fig4_26_sim15_b", { times = { 0.1 } }, "Sim 15, reading (b): shape at t = 0.1 s")
  try("nodes", "wave_free_sim9", "fig4_19_sim9_z", { axis = "z" }, "Sim 9: z of nodes 1, 50, 100 vs time")
  try("shape", "curvature_only_free_k15", "fig4_12_k15_free", nil, "Curvature only, kappa1 = 15, free: shape (Fig. 4.12)")
  try("shape", "curvature_contact_free_k15", "fig4_12_k15_free_contact", nil, "The same with contact (d = 0.1 um)")
  return made
end

-- log-distance of a value to a target (nil-safe)
local function logdist(v, want)
  if not v or not want or v <= 0 or want <= 0 then return math.huge end
  return math.abs(math.log(v / want))
end

-- An error for a reading whose runs are missing.
local function need(R, ...)
  local missing = {}
  for _, key in ipairs { ... } do
    if not R[key] then missing[#missing + 1] = key end
  end
  if #missing > 0 then error("needs the runs of " .. table.concat(missing, ", ") .. ", which failed or were not run", 0) end
end

---------------------------------------------------------------------------
-- The readings as data.

-- Reading 1: step-exact rows of Tables 4.3-4.6 at mu = 8.9e-8, and the wave
-- runs under both base viscosities (each side nil if its job did not run).
local function viscosity_reading(R)
  local d = { exact = 0, rows = 0 }
  for _, key in ipairs { "table_4_3", "table_4_4", "table_4_5", "table_4_6" } do
    need(R, key)
    for _, row in ipairs(R[key].rows) do
      d.rows = d.rows + 1
      if row.ours == row.thesis then d.exact = d.exact + 1 end
    end
  end
  local standard = find(R.table_4_3.runs, function(r) return r.value == STANDARD_A end)
  d.standard = standard and { completed = standard.steps,
                              printed = published.steps(published.table_4_3, STANDARD_A) }
  if not (R.wave_mu8 and R.wave_mu7) then return d end
  d.closer, d.unstable, d.waves = { 0, 0 }, {}, {}
  for _, s in ipairs { 1, 6, 7 } do
    local w = { sim = s, want = published.wave_free[s].v,
                mu8 = find(R.wave_mu8.runs, function(r) return r.sim == s end),
                mu7 = find(R.wave_mu7.runs, function(r) return r.sim == s end) }
    w.v8 = w.mu8 and not w.mu8.error and w.mu8.v or nil
    w.v7 = w.mu7 and not w.mu7.error and w.mu7.v or nil
    if w.v8 and w.v7 then
      local i = logdist(w.v8, w.want) < logdist(w.v7, w.want) and 1 or 2
      d.closer[i] = d.closer[i] + 1
    end
    for _, r in ipairs { w.mu8 or false, w.mu7 or false } do
      if r and r.error then d.unstable[#d.unstable + 1] = string.format("Sim %d at mu = %g", s, r.mu) end
    end
    d.waves[#d.waves + 1] = w
  end
  local a = find(R.wave_mu8.runs, function(r) return r.sim == 1 end)
  local b = find(R.wave_mu7.runs, function(r) return r.sim == 1 end)
  if a and b and a.amp and b.amp then
    local want = published.sim_1_amplitude.amplitude
    d.sim1 = { want = want, amp8 = a.amp[1], amp7 = b.amp[1],
               pick = logdist(a.amp[1], want) < logdist(b.amp[1], want) and "8.9e-8" or "8.9e-7" }
  end
  return d
end

-- Reading 2: Case 3's energy under both tether readings, and which is the
-- closer to the printed level; the stability number of S = 50 at mu = 8.9e-8.
local function tether_reading(R)
  need(R, "tether150")
  local want = published.case_3_energy
  local S, mu = thesis.readings.a.S, thesis.readings.b.mu
  local d = { want = want, S = S, mu = mu, cases = {},
              stability = thesis.standard.dt * S * rodlab.self_mobility(mu, thesis.standard.eps) }
  local best = math.huge
  for _, rd in ipairs { "a", "b", "a8" } do
    local runs = rd == "a8" and runs_of(R, "tether150_a8") or R.tether150.runs
    local r = runs and find(runs, function(x) return x.case == 3 and x.reading == rd end)
    if r and r.data and not r.error then
      local c = { reading = rd, note = thesis.readings[rd].note, e0 = r.data.total[1], t = r.t,
                  e_end = r.energy.total, t1 = want.t - 5e-4,
                  e1 = thesis.at(r.data, "total", want.t - 5e-4), e2 = thesis.at(r.data, "total", want.t) }
      c.change = (c.e2 - c.e1) / c.e1
      d.cases[#d.cases + 1] = c
      local dist = logdist(c.e2, want.energy) + math.abs(c.change) * 10
      if dist < best then d.best, best = rd, dist end
      d[rd] = c
    end
  end
  if d.a8 and d.b then d.a8_b = (d.a8.e2 - d.b.e2) / d.b.e2 end
  return d
end

-- Reading 3: (0.5, 2.5) by Eq. 4.7-4.8 and by Eq. 4.13, against Sim 8's
-- printed period and speed.
local function helix_reading(R)
  local sim8 = published.wave_free[8]
  local d = { sim8 = sim8 }
  d.kr, d.tr = helix.from_rh(0.5, 2.5)
  d.kp, d.tp = helix.from_rp(0.5, 2.5)
  d.Tr, d.Tp = helix.period(d.tr, 2e4), helix.period(d.tp, 2e4)
  d.matches = math.abs(d.Tr - sim8.T) < 5e-9
  local s8 = find(runs_of(R, "wave_rest"), function(r) return r.sim == 8 end)
  local s8p = find(runs_of(R, "wave_rp"), function(r) return r.sim == 8 end)
  if s8 and s8p and s8.v and s8p.v then
    d.rh = { v = s8.v, dir = analysis.direction(s8.vel) }
    d.rp = { v = s8p.v, dir = analysis.direction(s8p.vel) }
    d.closer = logdist(s8.v, sim8.v) < logdist(s8p.v, sim8.v) and "Eq. 4.7-4.8" or "Eq. 4.13"
  end
  return d
end

-- Table 4.4's odd entry: our count and its neighbours', where the printed
-- count is reached (a3_for's bisection, passed in as a3), and whether the
-- energy recrosses the stop level.
local function a3_reading(R, a3)
  need(R, "table_4_4")
  if not a3.found then error("the bisection failed: " .. tostring(a3.error), 0) end
  local t44 = published.table_4_4
  local i
  for k, v in ipairs(t44.values) do if v == ODD_A3 then i = k end end
  local d = { a3 = ODD_A3, lo_a3 = t44.values[i - 1], hi_a3 = t44.values[i + 1], printed = t44.steps[i],
              found = a3.found, ends = a3.ends }
  -- our count and whether it is the printed one, by a3 (rows and runs go together)
  local steps, matches = {}, {}
  for k, r in ipairs(R.table_4_4.runs) do
    local row = R.table_4_4.rows[k]
    steps[r.value], matches[r.value] = r.thesis_steps, row.ours == row.thesis
  end
  d.ours, d.lo, d.hi = steps[ODD_A3], steps[d.lo_a3], steps[d.hi_a3]
  d.neighbours_ok = matches[d.lo_a3] and matches[d.hi_a3]
  local function between(x) return (x - d.lo) * (x - d.hi) <= 0 end
  d.ours_between, d.printed_between = between(d.ours), between(d.printed)
  d.window = 2 * d.printed
  d.crossings, d.first = crossings(ODD_A3 * 1e-3, thesis.section_4_1.stop, d.window)
  return d
end

-- Statements of the thesis that compare two runs, as rows.
local function comparisons(R)
  local rows = {}
  local s8 = find(runs_of(R, "wave_rest"), function(r) return r.sim == 8 end)
  local function late_mean(r)
    local v, sum, n = r.data.total, 0, 0
    for i = (#v + 1) // 2, #v do sum, n = sum + v[i], n + 1 end
    return sum / n
  end
  local ratio = published.sim_13_over_8
  for _, rd in ipairs { "a", "b" } do
    local s13 = find(runs_of(R, "wave_teth"), function(r) return r.sim == 13 and r.reading == rd end)
    if s8 and s8.data and s13 and s13.data then
      rows[#rows + 1] = thesis.row {
        label = "Sim 13 (" .. rd .. ") / Sim 8", quantity = "ratio of mean energies over the second half of the run",
        thesis = ratio.ratio, where = ratio.where, ours = late_mean(s13) / late_mean(s8), compare = "rel:0.3",
        note = string.format("Sim 13 %.3g %s over t <= %g s, Sim 8 %.3g %s over t <= %g s; thesis: 'approximately twice'",
          late_mean(s13), U.energy, s13.t, late_mean(s8), U.energy, s8.t),
        why = "depends on the tether reading (Reading 2) and the run length" }
    end
  end
  return rows
end

---------------------------------------------------------------------------
-- The readings as prose: each takes the data and an output function p.

local function viscosity_prose(d, p)
  local std = d.standard
  p(string.format("Free relaxation: at mu = 8.9e-8 " .. U.viscosity .. ", %d of the %d rows of Tables 4.3-4.6 come out " ..
    "step-exact as completed steps + 1 (standard case: %s completed, printed %s).", d.exact, d.rows,
    fmt(std and std.completed), fmt(std and std.printed)))
  if not d.waves then return end
  p(" Waves, run under each base viscosity (Sim 6 = base x 100, Sim 7 = base / 10):\n")
  p("| sim | thesis v (um/s) | v at base 8.9e-8 | v at base 8.9e-7 | x amplitude node 1 / node 100, base 8.9e-8 (um) | same, base 8.9e-7 | E max 8.9e-8 / 8.9e-7 (" .. U.energy .. ") |")
  p("|---|---|---|---|---|---|---|")
  local function amp(r)
    if not r then return "-" end
    if r.error then return "unstable" end
    return fmt(r.amp and r.amp[1]) .. " / " .. fmt(r.amp and r.amp[3])
  end
  for _, w in ipairs(d.waves) do
    p(string.format("| %d | %s | %s | %s | %s | %s | %s / %s |", w.sim, fmt(w.want), fmt(w.v8), fmt(w.v7),
      amp(w.mu8), amp(w.mu7), fmt(w.mu8 and w.mu8.emax), fmt(w.mu7 and w.mu7.emax)))
  end
  p("")
  p(string.format("Speeds: base 8.9e-8 is closer (log distance) to the printed speed in %d sim(s), base 8.9e-7 in %d.",
    d.closer[1], d.closer[2]))
  if #d.unstable > 0 then
    p(" Unstable for forward Euler at dt = 1e-7 s (stopped by the blow-up check): " .. table.concat(d.unstable, ", ") .. ".")
  end
  if d.sim1 then
    p(string.format(" The thesis text gives Sim 1 end-node amplitudes near %s um: node 1 reaches %s um at 8.9e-8 and " ..
      "%s um at 8.9e-7, which favours %s.", as_printed(d.sim1.want), fmt(d.sim1.amp8), fmt(d.sim1.amp7), d.sim1.pick))
  end
  p(" Speeds depend on the unprinted measurement window (reading 4), amplitudes do not; where the two " ..
    "disagree the amplitude is the firmer evidence.")
end

local function tether_prose(d, p)
  local want = d.want
  for _, c in ipairs(d.cases) do
    p(string.format("Case 3, reading (%s) (%s): E(0) = %s %s, E(%g s) = %s, E(%g s) = %s " ..
      "(change over that last 0.5 ms: %+.1f%%); at t = %g s: %s.", c.reading, c.note,
      fmt(c.e0), U.energy, c.t1, fmt(c.e1), want.t, fmt(c.e2), 100 * c.change, c.t, fmt(c.e_end)))
  end
  p(string.format(" The thesis: Case 3 'levels off at approximately %s fJ in %s s'. A tether S = %g at mu = %s is " ..
    "unstable for forward Euler (dt S/(4 pi mu eps) = %.2g > 2): reading (a8) runs it with the stiff integrator.",
    as_printed(want.energy), as_printed(want.t), d.S, as_printed(d.mu), d.stability))
  if d.a8_b then
    p(string.format(" At t = %g s the energies of readings (a8) and (b) differ by %+.2g%%: a point force S = %g " ..
      "and a force density S ds = %g hold node 1 alike at this viscosity.", want.t, 100 * d.a8_b, d.S,
      thesis.readings.b.S))
  end
  if d.best then
    p(string.format(" Closer to a levelled-off energy near %s at %s s (log distance plus 10 x the late " ..
      "relative change): reading (%s).", as_printed(want.energy), as_printed(want.t), d.best))
  end
end

local function helix_prose(d, p)
  p(string.format("(0.5, 2.5) by Eq. 4.7-4.8 gives (kappa, tau) = (%.4f, %.4f) and Sim 8's period " ..
    "2 pi/(tau sigma) = %.5g s; by Eq. 4.13 (the (%.4f, %.4f) that Tables 4.11/4.14/4.15 print) %.5g s. " ..
    "The thesis prints %s s, which %s.", d.kr, d.tr, d.Tr, d.kp, d.tp, d.Tp, as_printed(d.sim8.T),
    d.matches and "is Eq. 4.7-4.8's" or "matches neither"))
  if d.closer then
    p(string.format(" Sim 8's speed: %s um/s towards %s with Eq. 4.7-4.8, %s um/s towards %s with Eq. 4.13; the " ..
      "thesis prints %s um/s towards %s, closer to %s.", fmt(d.rh.v), d.rh.dir, fmt(d.rp.v), d.rp.dir,
      as_printed(d.sim8.v), d.sim8.dir, d.closer))
  end
end

local function a3_prose(d, p)
  local printed = as_printed(d.printed)
  p(string.format("Ours: %s (completed + 1); its neighbours give %s (a3 = %ge-3) and %s (%ge-3), %s. " ..
    "Ours %s between them; the printed %s %s. ", fmt(d.ours), fmt(d.lo), d.lo_a3, fmt(d.hi), d.hi_a3,
    d.neighbours_ok and "as printed" or "not both as printed",
    d.ours_between and "lies" or "does not lie", printed, d.printed_between and "does too" or "does not"))
  for _, e in ipairs(d.ends) do
    p(string.format("From a3 = %.4g e-3 to %.4g e-3 the count goes from %d to %d. ", e.lo * 1e3, e.hi * 1e3, e.slo, e.shi))
  end
  if #d.found > 0 then
    local list = {}
    for i, v in ipairs(d.found) do list[i] = string.format("%.4g e-3", v * 1e3) end
    p("A count of " .. printed .. " is reached at a3 = " .. table.concat(list, " or ") ..
      " " .. U.bending_modulus .. " (bisection over our runs). ")
  else
    p("No a3 in those ranges gives " .. printed .. ". ")
  end
  p(string.format("Over %d steps at a3 = %ge-3 the energy crosses the level 1e-2 %d time(s), first after %s completed steps, " ..
    "so %s. With every other entry matching completed + 1, the printed %s is not a counting convention: it " ..
    "belongs to another parameter set or is a transcription error.", d.window, d.a3, d.crossings, fmt(d.first),
    d.crossings == 1 and "no later recrossing could give a larger count" or "the energy recrosses the level", printed))
end

-- Each reading: its heading, its data function and its prose.
local READINGS = {
  { "Reading 1: the viscosity of the free-rod and wave runs", viscosity_reading, viscosity_prose },
  { "Reading 2: the tether", tether_reading, tether_prose },
  { "Reading 3: (kappa, tau) of Sims 8-16", helix_reading, helix_prose },
  { "Table 4.4, a3 = 35.5e-3", a3_reading, a3_prose },
}

---------------------------------------------------------------------------
-- Paths of the links in the report.

-- The working directory, for links between relative and absolute paths.
local function cwd()
  local p <close> = assert(io.popen("pwd", "r"))
  return (p:read("l"))
end

-- The components of path, made absolute against dir and lexically normalised.
local function components(path, dir)
  if path:sub(1, 1) ~= "/" then path = dir .. "/" .. path end
  local parts = {}
  for part in path:gmatch("[^/]+") do
    if part == ".." then parts[#parts] = nil
    elseif part ~= "." then parts[#parts + 1] = part end
  end
  return parts
end

-- The path of `target` relative to the directory holding `file`.
local function link_path(file, target)
  local here = cwd()
  local from = components(file, here)
  from[#from] = nil
  local to = components(target, here)
  local i = 1
  while from[i] and from[i] == to[i] do i = i + 1 end
  local out = {}
  for _ = i, #from do out[#out + 1] = ".." end
  for j = i, #to do out[#out + 1] = to[j] end
  return #out > 0 and table.concat(out, "/") or "."
end

---------------------------------------------------------------------------

report.relax_series = relax_series

function report.run(opts)
  opts = opts or {}
  local mode = opts.mode or "full"
  local root = scenario.root()
  local out = opts.output or (root .. "/docs/REPRODUCTION.md")
  local figdir = opts.figdir or (root .. "/docs/figures")
  local rundir = opts.rundir or "runs"
  for _, dir in ipairs { figdir, rundir, out:match("^(.+)/[^/]*$") } do
    local ok, err = rodlab.mkdir(dir)
    if not ok then error("report: cannot make " .. dir .. ": " .. err, 2) end
  end
  local R, failed, walls, skipped = {}, {}, {}, {}
  local start = thesis.now()
  local todo = opts.jobs or jobs(mode)
  -- the report's sections: SECTIONS' order, then any other job in its own
  local order, known = {}, {}
  for i, key in ipairs(SECTIONS) do order[i], known[key] = key, true end
  for _, j in ipairs(todo) do
    local key = j.key or j[1]
    if not known[key] then order[#order + 1], known[key] = key, true end
  end
  for _, j in ipairs(todo) do
    local key = j.key or j[1]
    if j.skip then
      skipped[#skipped + 1] = j
    else
      io.stderr:write("report: " .. key .. "\n")
      local t0 = thesis.now()
      local ok, res = pcall(scenario.run, root .. "/scenarios/thesis/" .. j[1] .. ".lua",
                            thesis.with({ outdir = rundir }, j[2] or {}))
      if ok then R[key] = res else
        failed[key] = tostring(res)
        io.stderr:write("report: " .. key .. " failed: " .. failed[key] .. "\n")
      end
      walls[#walls + 1] = { key = key, wall = thesis.now() - t0, error = failed[key] }
    end
  end
  local a3 = {}
  do
    local ok, found, ends = pcall(a3_for, published.steps(published.table_4_4, ODD_A3))
    if ok then a3.found, a3.ends = found, ends else a3.error = found end
  end
  local series_ok, series = pcall(relax_series, figdir)
  local figs = figures(figdir, rundir, R)
  local cost = step_cost(R)
  local figlink = link_path(out, figdir)

  local L = {}
  local function p(s) L[#L + 1] = s end
  -- a failure's message on one line
  local function oneline(msg) return (tostring(msg):gsub("\n", " ")) end
  p("# Reproduction of the thesis simulations")
  p("")
  p("Generated by `rodlab report" .. (mode == "quick" and " --quick" or mode == "long" and " --long" or "") ..
    "` (lua/rodlab/report.lua) from the scenarios in scenarios/thesis/; rodlab " .. rodlab.version ..
    " (" .. rodlab.git_revision .. "), " .. os.date("!%Y-%m-%d %H:%M UTC") .. ". Every number below comes from " ..
    "this run; thesis values are those the master's thesis \"Study of whirling instability\" prints, cited by table " ..
    "and section (lua/rodlab/published.lua). Mode: " ..
    mode .. (mode == "quick" and " (short runs: speeds and energies from shorter windows than the full report)" or "")
    .. ".")
  p("")
  p(string.format("Units: the thesis' (decagram, um, s; rodlab.units.thesis): energies in %s = 10 fJ, which " ..
    "the thesis labels \"fJ\" (its numbers are in this unit and are compared as printed), viscosity in %s " ..
    "(water 8.9e-8), a in %s, b in %s, tether stiffness in %s.", U.energy, U.viscosity, U.bending_modulus,
    U.force, U.stiffness))
  p("")
  p("Conventions: step counts are completed steps + 1 (the thesis printed the index of the step whose " ..
    "pre-update energy passed the test). Speeds are node-1 displacement over the stated window of whole periods " ..
    "after the first two periods. 'reproduced' means equal (step counts) or within the stated tolerance; " ..
    "'qualitative' rows have no number in the thesis to compare with.")
  p("")
  p("## Readings")
  p("")
  for _, reading in ipairs(READINGS) do
    local title, data, prose = reading[1], reading[2], reading[3]
    p("### " .. title .. "\n")
    local ok, d = pcall(data, R, a3)
    if ok then ok, d = pcall(prose, d, p) end
    if not ok then p("Not settled in this report: " .. oneline(d) .. ".") end
    p("")
  end
  for _, key in ipairs(order) do
    local res = R[key]
    if res then
      p("## " .. (res.title or key))
      p("")
      render_rows(p, res.rows, key == "table_4_4" and "see Readings, 'Table 4.4, a3 = 35.5e-3'" or nil)
      p("")
      p(string.format("Wall time: %.1f s.", res.wall))
      p("")
    elseif failed[key] then
      p("## " .. key)
      p("")
      p("Failed: " .. oneline(failed[key]))
      p("")
    end
  end
  local cross = comparisons(R)
  if #cross > 0 then
    p("## Comparisons between runs")
    p("")
    render_rows(p, cross)
    p("")
  end
  if #skipped > 0 then
    p("## Not run in this report")
    p("")
    for _, j in ipairs(skipped) do
      local est = cost and cost * j.steps * (j.n / 100) ^ 2
      p(string.format("- %s (%s): not run in this report (needs %s steps at n = %d, ~%s min on this machine); " ..
        "`rodlab report --long` or `rodlab run scenarios/thesis/%s.lua` runs it.", j.what or j.key or j[1], j[1],
        fmt(j.steps), j.n, est and string.format("%.0f", est / 60) or "?", j[1]))
    end
    p("")
  end
  p("## Figures")
  p("")
  if series_ok then
    local S = thesis.section_4_1
    p(string.format("Fig. 4.2 / 4.3 from a relaxation to E <= 1e-4 (%d steps, t = %.4g s; helix radius %.4f um, " ..
      "axial distance per turn %.4f um; target %.4f, %.4f):", series.steps, series.t, series.fit.radius,
      series.fit.rise, helix.to_rh(math.sqrt(S.k1 ^ 2 + S.k2 ^ 2), S.k3)))
    p("")
    p(string.format("![energy per third](%s/fig4_2_thirds.png) ![end share](%s/fig4_3_end_share.png)", figlink, figlink))
    p("")
    p("(The first and last thirds' curves lie on top of each other: the free rod is symmetric end to end.)")
  else
    p("Fig. 4.2 / 4.3: the relaxation failed: " .. oneline(series))
  end
  p("")
  for _, f in ipairs(figs) do
    p(string.format("- %s: ![%s](%s/%s.png) ([svg](%s/%s.svg))", f.caption, f.name, figlink, f.name, figlink, f.name))
  end
  p("")
  p("## Wall time per scenario (this machine)")
  p("")
  p("| scenario | wall (s) | status |")
  p("|---|---|---|")
  for _, w in ipairs(walls) do
    p(string.format("| %s | %.1f | %s |", w.key, w.wall, w.error and "failed: " .. oneline(w.error) or "ok"))
  end
  p("")
  p(string.format("Step cost at n = 100 (Section 4.1 runs): %s us. Whole report: %.0f s.",
    cost and string.format("%.1f", cost * 1e6) or "?", thesis.now() - start))
  local f <close> = assert(io.open(out, "w"))
  f:write(table.concat(L, "\n"), "\n")
  return out, R
end

return report
