-- Fig. 4.12-4.13 re-run with contact: the curvature-only runs of
-- curvature_only.lua (a straight rod, Omega = (kappa1, 0, 0), kappa1 in 5,
-- 10, 15, 30, 45; free, and tethered under reading (b)), now with the
-- sim's contact (docs/model.md M42): a barrier k (d - r)^2 ln(d/r) between
-- segments closer than distance = 0.1 um that are more than d of arc apart,
-- stiffness = 20 (force per um). Without it the thesis' rods pass through
-- themselves (curvature_only.lua: minimum distances down to 0.01 um).
-- Resolution: at the thesis' ds = 0.1, kappa1 ds = 0.5 .. 4.5, so only
-- kappa1 = 5 resolves the curl (tests/test_contact.c runs kappa1 = 10 at
-- ds = 0.025); d = ds is below the 2 ds the sim warns of, kept to compare
-- with the thesis' resolution. Reported: the smallest distance between
-- nodes at least 2 apart over the whole run, sampled every `check` steps,
-- and whether it stayed above d/2.
-- Other parameters: n = 100, ds = 0.1 um, dt = 1e-7 s, eps = 0.5 um,
-- mu = 8.9e-8, a = 3.5e-3, b = 0.8, t_end = 0.002 s.
--   rodlab run scenarios/thesis/curvature_contact.lua kappas=45 ends=free
local thesis = require("rodlab.thesis")
local analysis = require("rodlab.analysis")

local P = thesis.params { t_end = 0.002, distance = 0.1, stiffness = 20, check = 100, outdir = "runs" }
local kappas = thesis.list("kappas", "5,10,15,30,45")
local ends = thesis.list("ends", "free,tethered")
local result = thesis.result("curvature_contact", "Fig. 4.12-4.13, curvature only, with contact")
for _, e in ipairs(ends) do
  for _, k in ipairs(kappas) do
    local mu = e == "tethered" and thesis.readings.b.mu or P.mu
    local rod = rodlab.rod { n = P.n, ds = P.ds }
    rod:moduli { a1 = P.a1, a2 = P.a2, a3 = P.a3, b1 = P.b1, b2 = P.b2, b3 = P.b3 }
    rod:intrinsic { k, 0, 0 }
    if e == "tethered" then rod:tether { node = 1, stiffness = thesis.readings.b.S, anchor = { 0, 0, 0 } } end
    local sim = rodlab.sim { rods = { rod }, mu = mu, eps = P.eps, dt = P.dt,
                             contact = { distance = P.distance, stiffness = P.stiffness } }
    local closest, ci, cj = math.huge, nil, nil
    local name = string.format("curvature_contact_%s_k%g", e, k)
    local path = thesis.path(P.outdir, name)
    local opts = { t_end = P.t_end, check_every = P.check, progress = false, stop = function()
      local d, i, j = analysis.min_distance(rod:positions(), 2)
      if d < closest then closest, ci, cj = d, i, j end
      return false
    end }
    if path ~= "" then opts.output, opts.every, opts.overwrite = path, 500, true end
    local t0 = rodlab.clock()
    local ok, err = pcall(sim.run, sim, opts)
    local r = { label = string.format("kappa1 = %g, %s", k, e), name = name, kappa = k, ends = e,
                path = path ~= "" and path or nil, wall = rodlab.clock() - t0, dmin = closest,
                pos = rod:positions(), energy = sim:energy(), contact_energy = sim:work().contact_energy }
    thesis.add_run(result, r)
    if not ok then
      r.error = tostring(err)
      result.rows[#result.rows + 1] = thesis.row { label = r.label, quantity = "self-contact with contact forces",
                                                   compare = "none", note = "stopped: " .. r.error }
      print(r.label .. ": " .. r.error)
    else
      local kept = closest > P.distance / 2
      r.kept = kept
      result.rows[#result.rows + 1] = thesis.row {
        label = r.label, quantity = string.format("min distance over the run, nodes >= 2 apart (contact d = %g)", P.distance),
        ours = kept and "no crossing" or "closer than d/2", compare = "none",
        note = string.format("min distance %.3g um (nodes %d, %d) > d/2 = %g: %s; E end %.3g, contact energy %.3g %s",
          closest, ci, cj, P.distance / 2, kept and "yes" or "no", r.energy.total, r.contact_energy,
          thesis.units.energy) }
      print(string.format("%s: min distance %.3g um (nodes %d, %d), %s d/2; %.1f s", r.label, closest, ci, cj,
        kept and "above" or "BELOW", r.wall))
    end
  end
end
return result
