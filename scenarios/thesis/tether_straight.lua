-- Thesis Section 4.2.1, Table 4.7, Fig. 4.5-4.7 (M = 150) and Fig. 4.10-4.11
-- (n=250): a straight rod (Eq. 4.1) tethered at node 1 to the origin
-- (Eq. 4.6) with Omega = (kappa, 0, tau) from (r, h) by Eq. 4.7-4.8:
-- Case 1 (0.5, 5) um, Case 2 (0.5, 2.5) um, Case 3 (0.05, 1) um.
-- Thesis outcomes: Case 1 a stable helix, Case 2 buckles near the tether
-- (M = 250: near node 100), Case 3 loops, energy levelling off near 0.15 (the thesis' "fJ", 10 fJ)
-- by t = 0.002 s (Fig. 4.6); q = 2.1509, 2.3264, 13.6525 turns (Eq. 4.9 with
-- L = M ds), tau = 0.9010, 0.9745, 5.7188 um^-1.
-- Parameters: n = 150 nodes (n=250 for Fig. 4.10), ds = 0.1 um, dt = 1e-7 s,
-- eps = 0.5 um, a = 3.5e-3 dag um^3 s^-2, b = 0.8 dag um s^-2, t_end = 0.01 s, samples and
-- output every 1000 steps; the buckle is located at the curvature maximum
-- outside the last trim = 5 nodes (the free end's boundary layer). Reading 2 of docs/REPRODUCTION.md: both stable
-- readings are run (readings=a,b): (a) mu = 8.9e-7 dag um^-1 s^-1, S = 50
-- dag s^-2 as printed; (b) mu = 8.9e-8, S ds = 5 dag s^-2 (tether in the force density).
-- S = 50 at mu = 8.9e-8 is unstable for forward Euler (see model.md): reading
-- a8 runs it with method = "bdf" (rtol = 1e-5), whatever method= says.
--   rodlab run scenarios/thesis/tether_straight.lua cases=3 readings=b t_end=0.002
--   rodlab run scenarios/thesis/tether_straight.lua cases=3 readings=a8 t_end=0.002
local thesis = require("rodlab.thesis")
local helix = require("rodlab.helix")
local analysis = require("rodlab.analysis")
local published = require("rodlab.published")

local defaults = { t_end = 0.01, every = 1000, outdir = "runs", trim = 5, n = 150 }
local P = thesis.params(defaults)
local cases = thesis.list("cases", "1,2,3")
local readings = thesis.list("readings", "a,b")
-- (r, h) of each case (um), Table 4.7
local rh = { { 0.5, 5 }, { 0.5, 2.5 }, { 0.05, 1 } }
local t47, fig411, e3 = published.table_4_7, published.fig_4_11, published.case_3_energy
local long = P.n == 250 -- Fig. 4.10-4.11

local result = thesis.result("tether_straight_" .. P.n, "Table 4.7, tethered straight rod, M = " .. P.n)
local function row(r) result.rows[#result.rows + 1] = thesis.row(r) end
for _, c in ipairs(cases) do
  local kappa, tau = helix.from_rh(rh[c][1], rh[c][2])
  local q = helix.turns(tau, P.n * P.ds)
  row { label = "Case " .. c, quantity = "twist tau (Eq. 4.8), 1/um", thesis = t47.tau[c], where = t47.where,
        ours = tau, compare = "rel:5e-4" }
  if P.n == 150 then
    row { label = "Case " .. c, quantity = "expected turns q (Eq. 4.9, L = M ds)", thesis = t47.q[c],
          where = t47.where, ours = q, compare = "rel:5e-4" }
  end
  for _, rd in ipairs(readings) do
    local R = thesis.readings[rd]
    local Q = thesis.with(P, { k1 = kappa, k2 = 0, k3 = tau, mu = R.mu, S = R.S, method = R.method or P.method,
                               rtol = R.rtol or P.rtol })
    local name = string.format("tether_straight_n%d_case%d_%s", P.n, c, rd)
    local r = thesis.shape_run(Q, thesis.path(P.outdir, name))
    r.label, r.case, r.reading, r.name = "Case " .. c .. " (" .. rd .. ")", c, rd, name
    thesis.add_run(result, r)
    local label = string.format("Case %d, reading (%s)", c, rd)
    if r.error then
      row { label = label, quantity = "run", compare = "none", note = "stopped: " .. r.error }
    else
      local s, kap = analysis.curvature(r.pos)
      -- the buckle: the curvature maximum away from the free end's boundary
      -- layer (the last `trim` nodes; curvature index i is node i + 1)
      local imax, kmax = 1, 0
      for i = 1, #kap - P.trim do if kap[i] > kmax then imax, kmax = i, kap[i] end end
      r.buckle_node = imax + 1
      local e0 = r.data.total[1]
      local e2 = thesis.at(r.data, "total", e3.t)
      local loops = #analysis.peaks(kap, 2 * kappa)
      local dmin = analysis.min_distance(r.pos, 10)
      print(string.format("%s: E(0) = %.4g, E(%g) = %.4g, E(end) = %.4g %s, max curvature %.3g at node %d, %d peaks > 2 kappa, min distance (|i-j|>=10) %.3g um, %.1f s",
        label, e0, e3.t, e2, r.energy.total, thesis.units.energy, kmax, r.buckle_node, loops, dmin, r.wall))
      if c == 3 then
        row { label = label, quantity = "total energy at t = " .. e3.t .. " s, " .. thesis.units.energy .. " (levels off)",
              thesis = e3.energy, where = e3.where, ours = e2, compare = "rel:0.2",
              note = string.format("E(0) = %.3g, E(t_end = %g s) = %.3g %s", e0, r.t, r.energy.total, thesis.units.energy),
              why = "the tether reading decides it (see Reading 2)" }
        row { label = label, quantity = "curvature peaks above 2 kappa (loops)",
              thesis = long and fig411.loops or nil, where = long and fig411.where or nil, ours = loops,
              compare = long and "exact" or "none",
              note = string.format("min distance between nodes >= 10 apart %.3g um", dmin),
              why = "loops counted as curvature peaks above 2 kappa, a proxy for the thesis' count by eye" }
      elseif c == 2 then
        row { label = label, quantity = "node of maximum curvature, last " .. P.trim .. " nodes excluded (buckling)",
              thesis = long and fig411.buckle_node or nil, where = long and fig411.where or nil,
              ours = r.buckle_node, compare = long and "rel:0.2" or "none",
              note = P.n == 150 and "thesis: near the tether" or nil,
              why = r.buckle_node <= 1 + P.trim
                and "the maximum is in the tethered end's boundary layer, no interior point is higher (see the curvature figure)"
                or "the tether reading decides it (see Reading 2); see the curvature figure" }
      else
        local fit = helix.fit(r.pos, 10)
        row { label = label, quantity = "achieved helix radius (stable helix), um", thesis = rh[c][1],
              where = "Table 4.7 (the prescribed radius)", ours = fit.radius, compare = "rel:0.1",
              note = string.format("axial distance per turn %.3g um (target %g)", fit.rise, rh[c][2]),
              why = "shape at t_end, not yet relaxed under this reading" }
      end
    end
  end
end
return result
