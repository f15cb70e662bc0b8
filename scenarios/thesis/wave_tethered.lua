-- Thesis Section 4.3.2, Tables 4.14-4.15, Fig. 4.21-4.27, Sims 11-16: the
-- bending wave of Eq. 4.11 on a straight rod tethered at node 1 (Eq. 4.6).
-- Sim 11: sigma = 5e4 um/s, (r, p) = (1, 3) -> (kappa, tau) = (0.1, 0.3)
-- (Eq. 4.13), T = 4.1888e-4 s; Sim 12: sigma = 1e5, (1, 3), T = 2.0944e-4;
-- Sim 13: sigma = 2e4, (0.5, 2.5), T = 3.2239e-4, energy about twice Sim 8's;
-- Sim 14: sigma = 1e4, T = 6.4478e-4, mid-point amplitude grows to 1.5 by
-- t = 0.2 s, energy ~0.035 (the thesis' "fJ", 10 fJ); Sim 15: sigma = -1000, T = 0.0065, shape at
-- 0.1 s; Sim 16: sigma = -2e4, T = 3.2239e-4, buckles by 0.002 s, energy
-- ~0.14. (0.5, 2.5) is read as (kappa, tau) = (1.2245, 0.9745) (reading
-- 3). Other parameters: n = 100, ds = 0.1 um, dt = 1e-7 s, eps = 0.5 um,
-- a = 3.5e-3 dag um^3 s^-2, b = 0.8 dag um s^-2. Tether readings (reading 2): (a)
-- mu = 8.9e-7, S = 50; (b) mu = 8.9e-8, S ds = 5 (readings=a,b).
-- t_end = 0.01 s (Sim 14: t_end14 = 0.2 s = 2e6 steps, Sim 15: t_end15 = 0.1).
--   rodlab run scenarios/thesis/wave_tethered.lua sims=16 readings=b t_end=0.002
local thesis = require("rodlab.thesis")
local helix = require("rodlab.helix")
local analysis = require("rodlab.analysis")
local published = require("rodlab.published")

local defaults = { t_end = 0.01, t_end14 = 0.2, t_end15 = 0.1, every = 100, outdir = "runs" }
local P = thesis.params(defaults)
local sims = thesis.list("sims", "11,12,13,14,15,16")
local readings = thesis.list("readings", "a,b")
local k13, t13 = helix.from_rp(1, 3)
local k25, t25 = helix.from_rh(0.5, 2.5)
-- The wave of each sim (kappa, tau, sigma), Tables 4.14-4.15, and the
-- published energy and amplitude its run is compared with.
local spec = {
  [11] = { wave = { k13, t13, 5e4 } },
  [12] = { wave = { k13, t13, 1e5 } },
  [13] = { wave = { k25, t25, 2e4 } },
  [14] = { wave = { k25, t25, 1e4 }, text = published.sim_14 },
  [15] = { wave = { k25, t25, -1000 } },
  [16] = { wave = { k25, t25, -2e4 }, text = published.sim_16 },
}
local result = thesis.result("wave_tethered", "Sims 11-16, tethered rod, helical bending wave")
local function row(r) result.rows[#result.rows + 1] = thesis.row(r) end
for _, i in ipairs(sims) do
  local sp, pub = spec[i], published.wave_tethered[i]
  row { label = "Sim " .. i, quantity = "period T, s", thesis = pub.T, where = pub.where,
        ours = helix.period(sp.wave[2], sp.wave[3]), compare = "sig",
        why = "the printed period is rounded the other way (Sim 9, same tau and sigma, prints 0.0064)" }
  for _, rd in ipairs(readings) do
    local R = thesis.readings[rd]
    local Q = thesis.with(P, { wave = sp.wave, mu = R.mu, S = R.S,
                               t_end = (i == 14 and P.t_end14) or (i == 15 and P.t_end15) or P.t_end })
    local name = string.format("wave_tethered_sim%d_%s", i, rd)
    local r = thesis.shape_run(Q, thesis.path(P.outdir, name))
    local label = string.format("Sim %d, reading (%s)", i, rd)
    r.label, r.name, r.sim, r.reading = label, name, i, rd
    thesis.add_run(result, r)
    if r.error then
      row { label = label, quantity = "run", compare = "none", note = "stopped: " .. r.error }
    else
      local d = r.data
      local amp = analysis.amplitude(d.t, analysis.component(d.X[r.mid], 1))
      local note = string.format("t_end %g s; E end %.3g %s, max %.3g; mid-node x amplitude %.3g um; node-1 drift %.3g um",
        r.t, r.energy.total, thesis.units.energy, thesis.max(d.total), amp, math.sqrt(r.pos[1][1] ^ 2 + r.pos[1][2] ^ 2 + r.pos[1][3] ^ 2))
      local why = "depends on the tether reading (Reading 2) and t_end"
      local text = sp.text or {}
      if text.energy then
        row { label = label, quantity = "total energy at t_end, " .. thesis.units.energy, thesis = text.energy, where = text.where,
              ours = r.energy.total, compare = "rel:0.3", note = note, why = why }
      end
      if text.amplitude then
        row { label = label, quantity = "mid-node x amplitude, um", thesis = text.amplitude, where = text.where,
              ours = amp, compare = "rel:0.3", why = why }
      end
      if not sp.text then
        row { label = label, quantity = "total energy at t_end, " .. thesis.units.energy, ours = r.energy.total, compare = "none",
              note = note }
      end
      print(label .. ": " .. note .. string.format("; %.1f s", r.wall))
    end
  end
end
return result
