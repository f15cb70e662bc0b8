-- Resolution study of Sim 8's swimming speed (thesis Table 4.10: the free
-- rod of Table 4.9, L = 9.9 um, driven by the helical wave (kappa, tau) =
-- (1.2245, 0.9745) um^-1, sigma = 2e4 um/s, mu = 8.9e-8 dag um^-1 s^-1; see
-- scenarios/thesis/wave_free.lua), results in docs/PHYSICS.md:
--   dt     Delta t = 1e-7 ... 1.25e-8 s at n = 100, eps = 0.5 um: observed order;
--   ds     Delta s = 0.3 ... 0.0375 um (n = 34 ... 265) at fixed eps = 0.5;
--   ratio  the same Delta s at fixed eps/Delta s = 5 (eps = 1.5 ... 0.1875);
--   eps    eps = 1 ... 0.0625 um at fixed Delta s = 0.1 (n = 100), finer near
--          eps = 0.5, the radius of the helix the wave drives.
-- Measured over whole periods 20 to 24 (the start-up takes about ten): the
-- mean z velocity of node 1 (the thesis' measure, M32) and of the centroid,
-- the centroid's velocity from the node forces alone and from the node
-- torques alone (sim:velocities{ parts = true }), the change of the
-- centroid velocity between the two halves of the window (is the start-up
-- over?), the mean energy and the x amplitude of the middle node. Delta t
-- follows the springs' bound (M33), dt ~ ds eps. Negative velocities point
-- to -z, the direction of the wave's travel.
-- Each study writes outdir/swim_<study>.md, .dat and .png. About 15 minutes
-- in all on this 2-core machine (quick=true: seconds, for the tests).
--   rodlab run scenarios/studies/swim.lua study=eps outdir=runs/studies
local here = debug.getinfo(1, "S").source:match("^@(.*/)") or ""
local lib = dofile(here .. "lib.lua")

local P = lib.params { study = "dt,ds,ratio,eps", outdir = "runs/studies", quick = false,
                       torque = "thesis" }
local studies = {}
for s in P.study:gmatch("[^,]+") do studies[#studies + 1] = s end
local window = P.quick and { from = 1, to = 2, torque = P.torque } or { from = 20, to = 24, torque = P.torque }
local tag = P.torque == "thesis" and "" or "_" .. P.torque
local result = { studies = {} }

local function ladder(list)
  local rows = {}
  for i, c in ipairs(list) do
    local r = lib.swim(c.n, c.eps, c.dt, window)
    r.ratio = c.eps / r.ds
    if r.vc then r.share = r.vt / (r.vf + r.vt) end
    rows[i] = r
    print(string.format("n = %d, ds = %.4g, eps = %g, dt = %g: v1 = %s, vc = %s (force %s, torque %s) um/s%s, %.1f s",
      r.n, r.ds, r.eps, r.dt, lib.fmt(r.v1), lib.fmt(r.vc), lib.fmt(r.vf), lib.fmt(r.vt),
      r.error and (" (" .. r.error .. ")") or "", r.wall))
  end
  return rows
end

local function columns(first)
  local c = {}
  for _, x in ipairs(first) do c[#c + 1] = x end
  for _, x in ipairs {
    { key = "v1", head = "v node 1 (µm/s)", fmt = "%.5g" },
    { key = "vc", head = "v centroid (µm/s)", fmt = "%.5g" },
    { key = "vf", head = "from forces (µm/s)", fmt = "%.5g" },
    { key = "vt", head = "from torques (µm/s)", fmt = "%.5g" },
    { key = "drift", head = "drift over the window (µm/s)", fmt = "%.3g" },
    { key = "e_mean", head = "mean E", fmt = "%.4g" },
    { key = "amp", head = "x amplitude, middle node (µm)", fmt = "%.4g" },
  } do c[#c + 1] = x end
  return c
end

local ns = P.quick and { 34, 67 } or { 34, 67, 100, 133, 265 }
for _, study in ipairs(studies) do
  local list, cols, notes, plot = {}, nil, {}, nil
  if study == "dt" then
    local n = P.quick and 34 or 100
    for j = 0, P.quick and 2 or 3 do list[#list + 1] = { n = n, eps = 0.5, dt = 1e-7 / 2 ^ j } end
    cols = columns { { key = "dt", head = "Δt (s)", fmt = "%g" } }
    notes[1] = string.format("n = %d, Δs = %.4g µm, ε = 0.5 µm.", n, lib.L / (n - 1))
    plot = { x = 1, xlabel = "Δt (s)", title = "Sim 8: swimming speed against Δt (n = " .. n .. ", ε = 0.5 µm)" }
  elseif study == "ds" or study == "ratio" then
    for _, n in ipairs(ns) do
      local ds = lib.L / (n - 1)
      local eps = study == "ds" and 0.5 or 5 * ds
      list[#list + 1] = { n = n, eps = eps, dt = lib.stable_dt(ds, eps) }
    end
    cols = columns { { key = "n", head = "n", fmt = "%d" }, { key = "ds", head = "Δs (µm)", fmt = "%.4g" },
                     { key = "eps", head = "ε (µm)", fmt = "%.4g" }, { key = "ratio", head = "ε/Δs", fmt = "%.3g" },
                     { key = "dt", head = "Δt (s)", fmt = "%g" } }
    notes[1] = study == "ds" and "Fixed ε = 0.5 µm; L = 9.9 µm." or "Fixed ε/Δs = 5; L = 9.9 µm."
    plot = { x = 2, xlabel = "Δs (µm)", title = "Sim 8: swimming speed against Δs at "
             .. (study == "ds" and "fixed ε = 0.5 µm" or "fixed ε/Δs = 5") }
  elseif study == "eps" then
    for _, eps in ipairs(P.quick and { 0.5, 0.25 } or { 1, 0.75, 0.625, 0.55, 0.5, 0.45, 0.375, 0.25, 0.125, 0.0625 }) do
      list[#list + 1] = { n = P.quick and 34 or 100, eps = eps, dt = lib.stable_dt(P.quick and 0.3 or 0.1, eps) }
    end
    cols = columns { { key = "eps", head = "ε (µm)", fmt = "%.4g" }, { key = "ratio", head = "ε/Δs", fmt = "%.3g" },
                     { key = "dt", head = "Δt (s)", fmt = "%g" } }
    notes[1] = string.format("Fixed Δs = %s µm. The intrinsic helix has radius 0.5 µm and wavelength 6.45 µm.", P.quick and "0.3" or "0.1")
    plot = { x = 1, xlabel = "ε (µm)", title = "Sim 8: swimming speed against ε at fixed Δs = 0.1 µm" }
  else
    error("swim.lua: unknown study '" .. study .. "' (dt, ds, ratio, eps)", 0)
  end
  local rows = ladder(list)
  if study == "dt" then
    for i = 1, #rows - 2 do rows[i].p = lib.order(rows[i].vc, rows[i + 1].vc, rows[i + 2].vc) end
    for i = 1, #rows - 1 do rows[i].dv = math.abs(rows[i].vc - rows[i + 1].vc) end
    cols[#cols + 1] = { key = "dv", head = "\\|Δ v centroid\\| to Δt/2 (µm/s)", fmt = "%.3g" }
    cols[#cols + 1] = { key = "p", head = "order", fmt = "%.3f" }
  end
  local id = "swim_" .. study .. tag
  lib.write_table(P.outdir, id, "Sim 8 swimming, " .. study .. (tag ~= "" and (", torque " .. P.torque) or ""),
    cols, rows, notes)
  local ci = {}
  for i, c in ipairs(cols) do ci[c.key] = i end
  if study == "dt" then
    lib.plot(P.outdir, id, { { x = 1, y = ci.dv, title = "|v(Δt) − v(Δt/2)|, centroid" } },
      { xlabel = plot.xlabel, ylabel = "µm/s", title = plot.title })
  else
    lib.plot(P.outdir, id, { { x = plot.x, y = ci.vc, title = "|v|, centroid (towards −z)", abs = true },
                              { x = plot.x, y = ci.vf, title = "|part of the forces| (towards +z)", abs = true },
                              { x = plot.x, y = ci.vt, title = "|part of the torques| (towards −z)", abs = true } },
      { xlabel = plot.xlabel, ylabel = "speed (µm/s)", title = plot.title })
  end
  result.studies[study] = rows
end
result.files = lib.files
return result
