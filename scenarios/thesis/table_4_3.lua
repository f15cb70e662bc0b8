-- Thesis Section 4.1, Table 4.3, Fig. 4.4 (a), (b): a free straight rod
-- (Eq. 4.1) with intrinsic Omega = (1, 0, pi/2) um^-1 relaxes to its helix;
-- the bending moduli a1 = a2 are varied: 1.5, 3.5, 5.5, 9.5, 11.5 (x1e-3
-- dag um^3 s^-2). Reported: the number of steps until the total energy is
-- at or below 1e-2 (thesis units, 10 fJ). The thesis prints completed steps + 1 (its iStep tested the
-- pre-update energy); we count completed steps and add one to compare.
-- Other parameters (Tables 4.1, 4.2): M = n = 100 nodes, ds = 0.1 um,
-- dt = 1e-7 s, eps = 0.5 um, a3 = 3.5e-3 dag um^3 s^-2, b1 = b2 = b3 = 0.8 dag um s^-2,
-- free ends. Viscosity mu = 8.9e-8 dag um^-1 s^-1 (reading 1 of
-- thesis-simulations.md: Table 4.1 prints 8.9e-7, which makes every time ten
-- times longer; 8.9e-8 reproduces the step counts).
-- Override any of these on the command line, e.g.
--   rodlab run scenarios/thesis/table_4_3.lua values=3.5 outdir=""
local thesis = require("rodlab.thesis")
local published = require("rodlab.published")
return thesis.relax_sweep {
  id = "table_4_3", title = "Table 4.3: bending moduli a1 = a2",
  vary = { "a1", "a2" }, scale = 1e-3,
  published = published.table_4_3,
}
