-- Thesis end of Section 4.2.2, Fig. 4.12-4.13: a straight rod (Eq. 4.1) with
-- curvature only, Omega = (kappa1, 0, 0) um^-1, kappa1 in 5, 10, 15, 30, 45.
-- The text says tethered, the caption free: both are run (ends=free,tethered;
-- the tether under reading (b) of docs/REPRODUCTION.md, Reading 2, mu = 8.9e-8
-- dag um^-1 s^-1 with S ds = 5 dag s^-2; the free rod at mu = 8.9e-8, reading 1).
-- Reported: the minimum distance between nodes at least `gap` = 10 apart
-- (1 um of arc) at t_end, and whether it falls below contact = 0.1 um
-- (self-contact, Fig. 4.12). Note kappa1 ds = 4.5 rad per segment at
-- kappa1 = 45: the discretisation cannot resolve that loop.
-- Other parameters: n = 100, ds = 0.1 um, dt = 1e-7 s, eps = 0.5 um,
-- a = 3.5e-3 dag um^3 s^-2, b = 0.8 dag um s^-2, t_end = 0.002 s.
--   rodlab run scenarios/thesis/curvature_only.lua kappas=5 ends=free
local thesis = require("rodlab.thesis")
local analysis = require("rodlab.analysis")

local defaults = { t_end = 0.002, every = 500, outdir = "runs", gap = 10, contact = 0.1 }
local P = thesis.params(defaults)
local kappas = thesis.list("kappas", "5,10,15,30,45")
local ends = thesis.list("ends", "free,tethered")
local result = thesis.result("curvature_only", "Fig. 4.12-4.13, curvature only")
for _, e in ipairs(ends) do
  for _, k in ipairs(kappas) do
    local Q = thesis.with(P, { k1 = k, k2 = 0, k3 = 0 })
    if e == "tethered" then Q.mu, Q.S = thesis.readings.b.mu, thesis.readings.b.S end
    local name = string.format("curvature_only_%s_k%g", e, k)
    local r = thesis.shape_run(Q, thesis.path(P.outdir, name))
    local label = string.format("kappa1 = %g, %s", k, e)
    r.label, r.name, r.kappa, r.ends = label, name, k, e
    thesis.add_run(result, r)
    if r.error then
      result.rows[#result.rows + 1] = thesis.row { label = label, quantity = "self-contact", compare = "none",
                                                   note = "stopped: " .. r.error }
      print(label .. ": " .. r.error)
    else
      local d, i, j = analysis.min_distance(r.pos, P.gap)
      r.dmin = d
      local contact = d < P.contact and "contact" or "no contact"
      result.rows[#result.rows + 1] = thesis.row {
        label = label, quantity = "self-contact (min distance, nodes >= " .. P.gap .. " apart)",
        ours = contact, compare = "none",
        note = string.format("min distance %.3g um between nodes %d and %d; E end %.3g %s", d, i, j, r.energy.total,
                             thesis.units.energy) }
      print(string.format("%s: min distance %.3g um (nodes %d, %d), %s, %.1f s", label, d, i, j, contact, r.wall))
    end
  end
end
return result
