-- Thesis Section 4.2.1, Table 4.7, Fig. 4.5-4.7 (M = 150) and Fig. 4.10-4.11
-- (n=250): a straight rod (Eq. 4.1) tethered at node 1 to the origin
-- (Eq. 4.6) with Omega = (kappa, 0, tau) from (r, h) by Eq. 4.7-4.8:
-- Case 1 (0.5, 5) um, Case 2 (0.5, 2.5) um, Case 3 (0.05, 1) um.
-- Thesis outcomes: Case 1 a stable helix, Case 2 buckles near the tether
-- (M = 250: near node 100), Case 3 loops, energy levelling off near 0.15 fJ
-- by t = 0.002 s (Fig. 4.6); q = 2.1509, 2.3264, 13.6525 turns (Eq. 4.9 with
-- L = M ds), tau = 0.9010, 0.9745, 5.7188 um^-1.
-- Parameters: n = 150 nodes (n=250 for Fig. 4.10), ds = 0.1 um, dt = 1e-7 s,
-- eps = 0.5 um, a = 3.5e-3 pN um^2, b = 0.8 pN, t_end = 0.01 s, samples and
-- output every 1000 steps; the buckle is located at the curvature maximum
-- outside the last trim = 5 nodes (the free end's boundary layer). Reading 2 of thesis-simulations.md: both stable
-- readings are run (readings=a,b): (a) mu = 8.9e-7 g um^-1 s^-1, S = 50 pN/um
-- as printed; (b) mu = 8.9e-8, S ds = 5 pN/um (tether in the force density).
-- S = 50 at mu = 8.9e-8 is unstable for forward Euler (see model.md).
--   rodlab run scenarios/thesis/tether_straight.lua cases=3 readings=b t_end=0.002
local thesis = require("rodlab.thesis")
local helix = require("rodlab.helix")
local analysis = require("rodlab.analysis")

local defaults = { t_end = 0.01, every = 1000, outdir = "runs", trim = 5, n = 150 }
local P = thesis.params(defaults)
local cases = thesis.list("cases", "1,2,3")
local readings = thesis.list("readings", "a,b")
local spec = {
  [1] = { rh = { 0.5, 5 }, q = 2.1509, tau = 0.9010 },
  [2] = { rh = { 0.5, 2.5 }, q = 2.3264, tau = 0.9745 },
  [3] = { rh = { 0.05, 1 }, q = 13.6525, tau = 5.7188 },
}

local result = { id = "tether_straight_" .. P.n, title = "Table 4.7, tethered straight rod, M = " .. P.n,
                 rows = {}, runs = {}, wall = 0 }
local function row(...) result.rows[#result.rows + 1] = thesis.row(...) end
for _, c in ipairs(cases) do
  local sp = spec[c]
  local kappa, tau = helix.from_rh(sp.rh[1], sp.rh[2])
  local q = helix.turns(tau, P.n * P.ds)
  row("Case " .. c, "twist tau (Eq. 4.8), 1/um", sp.tau, tau, "1/um", "rel:5e-4")
  if P.n == 150 then
    row("Case " .. c, "expected turns q (Eq. 4.9, L = M ds)", sp.q, q, "", "rel:5e-4")
  end
  for _, rd in ipairs(readings) do
    local R = thesis.readings[rd]
    local Q = {}
    for k, v in pairs(P) do Q[k] = v end
    Q.k1, Q.k2, Q.k3, Q.mu, Q.S = kappa, 0, tau, R.mu, R.S
    local name = string.format("tether_straight_n%d_case%d_%s", P.n, c, rd)
    local r = thesis.shape_run(Q, thesis.path(P.outdir, name))
    r.label, r.case, r.reading, r.name = "Case " .. c .. " (" .. rd .. ")", c, rd, name
    result.wall = result.wall + r.wall
    result.runs[#result.runs + 1] = r
    local label = string.format("Case %d, reading (%s)", c, rd)
    if r.error then
      row(label, "run", nil, nil, "", "none", "stopped: " .. r.error)
    else
      local s, kap = analysis.curvature(r.pos)
      -- the buckle: the curvature maximum away from the free end's boundary
      -- layer (the last `trim` nodes; curvature index i is node i + 1)
      local imax, kmax = 1, 0
      for i = 1, #kap - P.trim do if kap[i] > kmax then imax, kmax = i, kap[i] end end
      r.buckle_node = imax + 1
      local e0 = r.data.total[1]
      local e2 = thesis.at(r.data, "total", 0.002)
      local loops = #analysis.peaks(kap, 2 * kappa)
      local dmin = analysis.min_distance(r.pos, 10)
      print(string.format("%s: E(0) = %.4g, E(0.002) = %.4g, E(end) = %.4g fJ, max curvature %.3g at node %d, %d peaks > 2 kappa, min distance (|i-j|>=10) %.3g um, %.1f s",
        label, e0, e2, r.energy.total, kmax, r.buckle_node, loops, dmin, r.wall))
      if c == 3 then
        row(label, "total energy at t = 0.002 s, fJ (levels off)", 0.15, e2, "fJ", "rel:0.2",
          string.format("E(0) = %.3g, E(t_end = %g s) = %.3g fJ", e0, r.t, r.energy.total),
          "the tether reading decides it (see Reading 2)")
        row(label, "curvature peaks above 2 kappa (loops)", P.n == 250 and 5 or nil, loops, "", P.n == 250 and "exact" or "none",
          string.format("min distance between nodes >= 10 apart %.3g um", dmin),
          "loops counted as curvature peaks above 2 kappa, a proxy for the thesis' count by eye")
      elseif c == 2 then
        row(label, "node of maximum curvature, last " .. P.trim .. " nodes excluded (buckling)", P.n == 250 and 100 or nil, r.buckle_node, "",
          P.n == 250 and "rel:0.2" or "none", P.n == 150 and "thesis: near the tether" or nil,
          r.buckle_node <= 1 + P.trim
            and "the maximum is in the tethered end's boundary layer, no interior point is higher (see the curvature figure)"
            or "the tether reading decides it (see Reading 2); see the curvature figure")
      else
        local fit = helix.fit(r.pos, 10)
        row(label, "achieved helix radius (stable helix), um", sp.rh[1], fit.radius, "um", "rel:0.1",
          string.format("axial distance per turn %.3g um (target %g)", fit.rise, sp.rh[2]),
          "shape at t_end, not yet relaxed under this reading")
      end
    end
  end
end
return result
