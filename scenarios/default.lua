-- rodlab's default scenario: thesis Section 4.1 (Table 4.3's standard case,
-- Fig. 4.1). A free straight rod (Eq. 4.1) with intrinsic curvature and
-- twist Omega = (1, 0, pi/2) um^-1 relaxes in Stokes flow to its helix; the
-- run stops when the total energy is at or below 1e-2 (thesis units, 10 fJ; the thesis prints
-- 5406 steps = completed steps + 1).
-- Parameters (Tables 4.1, 4.2): n = 100 nodes, ds = 0.1 um, dt = 1e-7 s,
-- eps = 0.5 um, a1 = a2 = a3 = 3.5e-3 dag um^3 s^-2, b1 = b2 = b3 = 0.8 dag um s^-2, free
-- ends; mu = 8.9e-8 dag um^-1 s^-1 (Reading 1 of docs/REPRODUCTION.md: the
-- printed 8.9e-7 gives ten times the thesis' step counts).
-- Writes out= (default default.h5, every 100 steps; out="" for none).
--   rodlab run scenarios/default.lua out=relax.h5 stop=1e-4
local thesis = require("rodlab.thesis")
local P = thesis.params(thesis.with(thesis.section_4_1, { every = 100, out = "default.h5" }))

local r = thesis.relax(P, P.out)
if r.error then error(r.error, 0) end
local e = r.energy
print(string.format("free rod, Omega = (%g, %g, %g) 1/um, n = %d, mu = %g", P.k1, P.k2, P.k3, P.n, P.mu))
print(string.format("stopped: %s after %d steps (thesis convention %d), t = %.6g s, %.2f s wall",
  r.reason, r.steps, r.thesis_steps, r.t, r.wall))
print(string.format("energy %.4g %s: bend %.3g, twist %.3g, shear %.3g, stretch %.3g",
  e.total, thesis.units.energy, e.bend, e.twist, e.shear, e.stretch))
print(string.format("helix radius %.4f um (target %.4f), axial distance per turn %.4f um (target %.4f)",
  r.fit.radius, r.target_r, r.fit.rise, r.target_h))
if P.out ~= "" then print("wrote " .. P.out) end
