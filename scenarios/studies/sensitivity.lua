-- How much of each thesis number is the physics it claims to show, and how
-- much the blob size eps and the spacing Delta s (docs/PHYSICS.md "What the
-- thesis' numbers depend on", the note for docs/REPRODUCTION.md):
--   tables  Tables 4.3-4.6: the step counts at the two ends of each table's
--           range and the standard case, at the thesis' resolution (n = 100,
--           ds = 0.1, eps = 0.5), at eps = 0.25 and 1 (ds = 0.1), and at
--           ds = 0.05 (n = 199, eps = 0.5); the table's span against the
--           change eps or ds makes to the standard case;
--   swims   Sims 1 and 8 (scenarios/thesis/wave_free.lua) at eps = 0.5, 0.25,
--           0.125: the centroid speed and its parts.
-- Writes outdir/sensitivity_tables.md and sensitivity_swims.md. About 2
-- minutes (quick=true: seconds).
--   rodlab run scenarios/studies/sensitivity.lua outdir=runs/studies
local here = debug.getinfo(1, "S").source:match("^@(.*/)") or ""
local lib = dofile(here .. "lib.lua")
local helix = require("rodlab.helix")

local P = lib.params { outdir = "runs/studies", quick = false, study = "tables,swims" }
local want = {}
for s in P.study:gmatch("[^,]+") do want[s] = true end
local result = {}

-- The steps to E <= 1e-2 as the thesis counts them at its dt = 1e-7 s
-- (ceil(t / dt) + 1, t the crossing time), so that runs at a smaller dt
-- compare directly; at dt = 1e-7 it is the completed steps + 1.
local function count(n, eps, moduli)
  local ds = lib.L / (n - 1)
  local r = lib.relax(n, eps, lib.stable_dt(ds, eps), { moduli = moduli, stops = { 1e-2 }, t_shape = 0 })
  return r.t_cross[1] and math.ceil(r.t_cross[1] / 1e-7) + 1
end

if want.tables then
  local base = { a1 = 3.5e-3, a2 = 3.5e-3, a3 = 3.5e-3, b1 = 0.8, b2 = 0.8, b3 = 0.8 }
  local tables = {
    { "4.3", { "a1", "a2" }, 1.5e-3, 11.5e-3, 4597, 6246 },
    { "4.4", { "a3" }, 1.5e-3, 37.5e-3, 8217, 2071 },
    { "4.5", { "b1", "b2" }, 0.4, 1.2, 5398, 5410 },
    { "4.6", { "b3" }, 0.4, 1.2, 5414, 5403 },
  }
  local settings = {
    { key = "thesis", n = 100, eps = 0.5, head = "ε = 0.5, Δs = 0.1 (thesis)" },
    { key = "eps25", n = 100, eps = 0.25, head = "ε = 0.25" },
    { key = "eps1", n = 100, eps = 1, head = "ε = 1" },
    { key = "ds05", n = 199, eps = 0.5, head = "Δs = 0.05" },
  }
  if P.quick then tables, settings = { tables[1] }, { settings[1], settings[2] } end
  local std = {}
  for _, st in ipairs(settings) do std[st.key] = count(st.n, st.eps, base) end
  local rows = { { what = "standard case (5406)" } }
  for _, st in ipairs(settings) do rows[1][st.key] = std[st.key] end
  for _, tb in ipairs(tables) do
    local row = { what = string.format("Table %s: %s %g → %g (thesis %d → %d, %+.1f%%)", tb[1],
      table.concat(tb[2], " = "), tb[3], tb[4], tb[5], tb[6], 100 * (tb[6] - tb[5]) / 5406) }
    for _, st in ipairs(settings) do
      local ends = {}
      for i, v in ipairs { tb[3], tb[4] } do
        local mod = {}
        for k, x in pairs(base) do mod[k] = x end
        for _, key in ipairs(tb[2]) do mod[key] = v end
        ends[i] = count(st.n, st.eps, mod)
      end
      row[st.key] = (ends[1] and ends[2]) and string.format("%d → %d (%+.2f%%)", ends[1], ends[2],
        100 * (ends[2] - ends[1]) / std[st.key]) or "-"
    end
    rows[#rows + 1] = row
    print(row.what, row.thesis, row.eps25 or "", row.eps1 or "", row.ds05 or "")
  end
  local cols = { { key = "what", head = "what the table varies" } }
  for _, st in ipairs(settings) do cols[#cols + 1] = { key = st.key, head = st.head, fmt = "%d" } end
  lib.write_table(P.outdir, "sensitivity_tables",
    "Tables 4.3-4.6: each table's trend against the change ε and Δs make", cols, rows,
    { "Steps to E ≤ 1e-2 as the thesis counts them at Δt = 1e-7 s (⌈crossing time / 1e-7 s⌉ + 1, so that runs at a smaller Δt compare); percentages of the standard case in the same column. L = 9.9 µm." })
  result.tables = rows
end

if want.swims then
  local k13, t13 = helix.from_rp(1, 3)
  local k25, t25 = helix.from_rh(0.5, 2.5)
  local sims = {
    { "Sim 1", { k13, t13, 2e4 }, 3, 8, 1.0 },
    { "Sim 8", { k25, t25, 2e4 }, 20, 24, 0.5 },
  }
  local rows = {}
  for _, sm in ipairs(sims) do
    for _, eps in ipairs(P.quick and { 0.5 } or { 0.5, 0.25, 0.125 }) do
      local r = lib.swim(P.quick and 34 or 100, eps, lib.stable_dt(P.quick and 0.3 or 0.1, eps),
        { wave = sm[2], from = P.quick and 1 or sm[3], to = P.quick and 2 or sm[4] })
      r.sim, r.radius, r.ratio_r = sm[1], sm[5], eps / sm[5]
      rows[#rows + 1] = r
      print(string.format("%s, eps = %g: vc = %s (force %s, torque %s), %.1f s", sm[1], eps, lib.fmt(r.vc),
        lib.fmt(r.vf), lib.fmt(r.vt), r.wall))
    end
  end
  lib.write_table(P.outdir, "sensitivity_swims", "Sims 1 and 8: the swimming speed against ε",
    { { key = "sim", head = "sim" }, { key = "radius", head = "helix radius r (µm)", fmt = "%g" },
      { key = "eps", head = "ε (µm)", fmt = "%g" }, { key = "ratio_r", head = "ε/r", fmt = "%.3g" },
      { key = "dt", head = "Δt (s)", fmt = "%g" }, { key = "vc", head = "v centroid (µm/s)", fmt = "%.4g" },
      { key = "vf", head = "from forces", fmt = "%.4g" }, { key = "vt", head = "from torques", fmt = "%.4g" },
      { key = "drift", head = "drift", fmt = "%.2g" }, { key = "amp", head = "x amplitude, middle node (µm)", fmt = "%.3g" },
      { key = "e_mean", head = "mean E", fmt = "%.3g" } }, rows,
    { "n = 100, Δs = 0.1 µm; Sim 1 over periods 3-8 (T = 1.05e-3 s), Sim 8 over periods 20-24 (T = 3.22e-4 s). Negative: towards −z, the direction the wave travels." })
  result.swims = rows
end
result.files = lib.files
return result
