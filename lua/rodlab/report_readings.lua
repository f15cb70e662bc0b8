-- The measurements of the reproduction report (rodlab.report's collect):
-- the readings of the thesis' ambiguities as plain data computed from the
-- scenarios' results (R: each job's returned table, by job key), the
-- comparisons between runs as rows, and the runs the report makes itself
-- (Fig. 4.2/4.3's relaxation, Table 4.4's bisection). Nothing here writes
-- prose: rodlab.report renders what these return with rodlab.report_text.
local rodlab = require("rodlab")
local analysis = require("rodlab.analysis")
local helix = require("rodlab.helix")
local thesis = require("rodlab.thesis")
local plot = require("rodlab.plot")
local published = require("rodlab.published")

local readings = {}

local U = thesis.units

-- Table 4.4's entry that does not reproduce (a3 = 35.5e-3 dag um^3 s^-2), and
-- Table 4.3's column of the standard set (a1 = a2 = 3.5e-3).
local ODD_A3, STANDARD_A = 35.5, 3.5

-- The first of `runs` for which pred is true.
local function find(runs, pred)
  for _, r in ipairs(runs or {}) do if pred(r) then return r end end
end
readings.find = find

-- The runs of job `key`, or nil if it failed or did not run.
local function runs_of(R, key)
  return R[key] and R[key].runs
end

-- Per-step cost at n = 100 from the relaxation sweeps (their wall time
-- over their cases' steps), for the estimates of runs left out (the sum is
-- O(n^2)).
function readings.step_cost(R)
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
function readings.relax_series(figdir)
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
function readings.viscosity(R)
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
  -- what the reading shows of a wave run
  local function summary(r)
    return r and { unstable = r.error ~= nil, amp = r.amp, emax = r.emax }
  end
  for _, s in ipairs { 1, 6, 7 } do
    local mu8 = find(R.wave_mu8.runs, function(r) return r.sim == s end)
    local mu7 = find(R.wave_mu7.runs, function(r) return r.sim == s end)
    local w = { sim = s, want = published.wave_free[s].v, mu8 = summary(mu8), mu7 = summary(mu7) }
    w.v8 = mu8 and not mu8.error and mu8.v or nil
    w.v7 = mu7 and not mu7.error and mu7.v or nil
    if w.v8 and w.v7 then
      local i = logdist(w.v8, w.want) < logdist(w.v7, w.want) and 1 or 2
      d.closer[i] = d.closer[i] + 1
    end
    for _, r in ipairs { mu8 or false, mu7 or false } do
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
function readings.tether(R)
  need(R, "tether150")
  local want = published.case_3_energy
  local S, mu = thesis.readings.a.S, thesis.readings.b.mu
  local d = { want = want, S = S, mu = mu, S_b = thesis.readings.b.S, cases = {},
              stability = thesis.standard.dt * S * rodlab.self_mobility(mu, thesis.standard.eps) }
  local best, by = math.huge, {}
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
      by[rd] = c
    end
  end
  if by.a8 and by.b then d.a8_b = (by.a8.e2 - by.b.e2) / by.b.e2 end
  return d
end

-- Reading 3: (0.5, 2.5) by Eq. 4.7-4.8 and by Eq. 4.13, against Sim 8's
-- printed period and speed.
function readings.helix(R)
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
function readings.a3(R, a3)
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
function readings.comparisons(R)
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

-- Table 4.4's odd entry as a3_for finds it: { found, ends } or { error }.
function readings.bisection()
  local ok, found, ends = pcall(a3_for, published.steps(published.table_4_4, ODD_A3))
  if ok then return { found = found, ends = ends } end
  return { error = found }
end

return readings
