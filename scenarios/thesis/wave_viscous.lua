-- Thesis Section 4.3.1, Table 4.12: the free rod with the bending wave of
-- Eq. 4.11 in a viscous fluid, mu = 8.9e-5 dag um^-1 s^-1 (as printed; the
-- thesis' standard 8.9e-7 x 100). Rows: sigma = 2e4 um/s with (r, p) = (1, 3)
-- (kappa, tau = 0.1, 0.3 by Eq. 4.13): v = 1e-4 um/s, max E = 1.7e-4 (thesis units, 10 fJ);
-- sigma = -100 with (0.5, 2.5) read as (kappa, tau) = (1.2245, 0.9745)
-- (reading 3): v = 0.0936, max E = 1.7e-4; sigma = -100 with (0.1, 1.5) by
-- Eq. 4.13 (kappa = 0.0442, tau = 0.6637): v = 0.0302, max E = 3.3e-5.
-- Other parameters: n = 100, ds = 0.1 um, dt = 1e-7 s, eps = 0.5 um,
-- a = 3.5e-3 dag um^3 s^-2, b = 0.8 dag um s^-2. Speed: node-1 displacement / t_end
-- (the periods at sigma = -100 are 0.064 s and 0.095 s, so t_end = 0.02 s
-- holds no whole period). t_end = 0.02 s by default.
--   rodlab run scenarios/thesis/wave_viscous.lua rows=1 t_end=0.002
local thesis = require("rodlab.thesis")
local helix = require("rodlab.helix")
local published = require("rodlab.published")

local defaults = { t_end = 0.02, every = 1000, outdir = "runs", mu = 8.9e-5 }
local P = thesis.params(defaults)
local which = thesis.list("rows", "1,2,3")
local k1, t1 = helix.from_rp(1, 3)
local k2, t2 = helix.from_rh(0.5, 2.5)
local k3, t3 = helix.from_rp(0.1, 1.5)
-- The columns of Table 4.12: the wave (kappa, tau, sigma).
local spec = {
  { wave = { k1, t1, 2e4 }, what = "(1, 3), sigma = 2e4" },
  { wave = { k2, t2, -100 }, what = "(0.5, 2.5), sigma = -100" },
  { wave = { k3, t3, -100 }, what = "(0.1, 1.5), sigma = -100" },
}
local t412 = published.table_4_12
local result = thesis.result("wave_viscous", "Table 4.12, mu = 8.9e-5")
local function row(r) result.rows[#result.rows + 1] = thesis.row(r) end
for _, i in ipairs(which) do
  local sp = spec[i]
  local Q = thesis.with(P, { wave = sp.wave })
  local r = thesis.shape_run(Q, thesis.path(P.outdir, "wave_viscous_row" .. i))
  local label = "Table 4.12 " .. sp.what
  r.label = label
  thesis.add_run(result, r)
  if r.error then
    row { label = label, quantity = "run", compare = "none", note = r.error }
  else
    local X = r.data.X[1]
    local d = math.sqrt((X[#X][1] - X[1][1]) ^ 2 + (X[#X][2] - X[1][2]) ^ 2 + (X[#X][3] - X[1][3]) ^ 2)
    local emax = thesis.max(r.data.total)
    -- the bend energy of the straight start in this wave's kappa: 1/2 a kappa^2 L
    local straight = rodlab.rod { n = P.n, ds = P.ds }
    straight:moduli { a1 = P.a1, a2 = P.a2 }
    local e_kappa = straight:intrinsic { sp.wave[1], 0, 0 }:energy().bend
    row { label = label, quantity = "node-1 displacement / t_end, um/s", thesis = t412.v[i], where = t412.where,
          ours = d / r.t, compare = "rel:0.2", note = string.format("over t_end = %g s", r.t),
          why = "the thesis does not print its run length (reading 4)" }
    row { label = label, quantity = "max energy, " .. thesis.units.energy, thesis = t412.emax[i], where = t412.where, ours = emax,
          compare = "rel:0.1", note = string.format("1/2 a kappa^2 L = %.3g %s", e_kappa, thesis.units.energy),
          why = "the thesis' value is not 1/2 a kappa^2 L of this kappa (see notes): it used another kappa" }
    print(string.format("%s: v = %.4g um/s, max E = %.4g %s, %.1f s", label, d / r.t, emax, thesis.units.energy, r.wall))
  end
end
return result
