-- Thesis Section 4.2.2, Table 4.8, Fig. 4.8-4.9: a rod started as the helix
-- (r, h) = (0.5, 2.5) um of Eq. 4.10 (node 1 at the origin), tethered there
-- (Eq. 4.6), with Omega = (1.22, 0, tau) um^-1: Case 4 tau = pi/2, Case 5
-- tau = pi, Case 6 tau = 2 pi. Thesis outcomes: Case 4 reaches 4.5 turns,
-- bend energy rises first then falls; Case 5 buckles near the bottom; Case 6
-- loops (three major loops). Table 4.8's prescribed radii 0.38, 0.73, 0.04 um
-- do not follow from its Omega (Eq. 4.7-4.8 give 0.308, 0.107, 0.030).
-- Parameters: n = 150, ds = 0.1 um, dt = 1e-7 s, eps = 0.5 um,
-- a = 3.5e-3 dag um^3 s^-2, b = 0.8 dag um s^-2, t_end = 0.01 s, samples every 1000 steps.
-- Reading 2: both tether readings, (a) mu = 8.9e-7, S = 50 and (b)
-- mu = 8.9e-8, S ds = 5 (readings=a,b).
--   rodlab run scenarios/thesis/tether_helix.lua cases=4 readings=b
local thesis = require("rodlab.thesis")
local helix = require("rodlab.helix")
local analysis = require("rodlab.analysis")
local published = require("rodlab.published")

local defaults = { t_end = 0.01, every = 1000, outdir = "runs", k1 = 1.22, n = 150 }
local P = thesis.params(defaults)
local cases = thesis.list("cases", "4,5,6")
local readings = thesis.list("readings", "a,b")
-- the prescribed twist of each case (1/um), Table 4.8
local taus = { [4] = math.pi / 2, [5] = math.pi, [6] = 2 * math.pi }
local start = { radius = 0.5, rise = 2.5 } -- the Eq. 4.10 start (um), Table 4.8
local t48, fig48 = published.table_4_8, published.fig_4_8

local result = thesis.result("tether_helix", "Table 4.8, tethered rod started as a helix")
local function row(r) result.rows[#result.rows + 1] = thesis.row(r) end

-- The start itself: handedness of the Eq. 4.10 helix (sign of its torsion)
-- and its discrete strains in the frames rodlab gives it, against Omega.
local start_turns
do
  local rod = rodlab.rod { n = P.n, ds = P.ds, helix = start }
  start_turns = analysis.turns(rod:positions())
  local _, tau = helix.frenet(rod:positions())
  local _, _, om = rod:strains()
  local mid = om[P.n // 2]
  row { label = "start", quantity = "torsion of the Eq. 4.10 helix (1/um; > 0 right-handed)",
        ours = tau[P.n // 2], compare = "none",
        note = string.format("strains of the start (k1, k2, k3) = (%.4f, %.4f, %.4f) 1/um against Omega = (%g, 0, tau > 0)",
          mid[1], mid[2], mid[3], P.k1) }
end
for _, c in ipairs(cases) do
  local tau = taus[c]
  row { label = "Case " .. c, quantity = "prescribed radius from Omega (Eq. 4.7-4.8), um",
        thesis = t48.radius[c], where = t48.where, ours = helix.to_rh(P.k1, tau), compare = "rel:0.05",
        why = "Table 4.8's radii do not follow from its own Omega by Eq. 4.7-4.8" }
  for _, rd in ipairs(readings) do
    local R = thesis.readings[rd]
    local Q = thesis.with(P, { k2 = 0, k3 = tau, mu = R.mu, S = R.S, helix = { start.radius, start.rise } })
    local name = string.format("tether_helix_case%d_%s", c, rd)
    local r = thesis.shape_run(Q, thesis.path(P.outdir, name))
    r.label, r.name = "Case " .. c .. " (" .. rd .. ")", name
    thesis.add_run(result, r)
    local label = string.format("Case %d, reading (%s)", c, rd)
    if r.error then
      row { label = label, quantity = "run", compare = "none", note = "stopped: " .. r.error }
    else
      local turns = analysis.turns(r.pos)
      local b0, bmax, bend = r.data.bend[1], thesis.max(r.data.bend), r.data.bend[#r.data.bend]
      local _, kap = analysis.curvature(r.pos)
      local imax, kmax = 1, 0
      for i = 1, #kap do if kap[i] > kmax then imax, kmax = i, kap[i] end end
      local loops = #analysis.peaks(kap, 2 * math.sqrt(P.k1 ^ 2))
      print(string.format("%s: turns %.2f, bend %.3g -> max %.3g -> %.3g %s, E end %.3g, max curvature %.3g at node %d, %d peaks, %.1f s",
        label, turns, b0, bmax, bend, thesis.units.energy, r.energy.total, kmax, imax + 1, loops, r.wall))
      if c == 4 then
        row { label = label, quantity = "turns reached", thesis = fig48.turns, where = fig48.where, ours = turns,
              compare = "rel:0.1",
              note = string.format("initial turns %.2f; bend energy %.3g -> max %.3g -> %.3g %s (thesis: rises, then falls)",
                start_turns, b0, bmax, bend, thesis.units.energy),
              why = "turns about one mean axis; the Eq. 4.10 start has the opposite handedness to Omega (start row)" }
      elseif c == 5 then
        row { label = label, quantity = "node of maximum curvature (thesis: buckles near the bottom)",
              ours = imax + 1, compare = "none" }
      else
        row { label = label, quantity = "curvature peaks above 2 kappa (thesis: three major loops)",
              thesis = fig48.loops, where = fig48.where, ours = loops, compare = "exact",
              note = string.format("min distance between nodes >= 10 apart %.3g um", analysis.min_distance(r.pos, 10)),
              why = "loops counted as curvature peaks above 2 kappa, a proxy for the thesis' count by eye" }
      end
    end
  end
end
return result
