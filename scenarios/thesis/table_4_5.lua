-- Thesis Section 4.1, Table 4.5, Fig. 4.4 (e): the relaxation of Section 4.1
-- (free straight rod, Omega = (1, 0, pi/2) um^-1) with the shear moduli
-- b1 = b2 varied: 0.4, 0.8, 1.2 dag um s^-2. Reported: steps until total energy
-- <= 1e-2 (thesis units, 10 fJ), as completed steps + 1 (the thesis' iStep convention).
-- Other parameters: n = 100, ds = 0.1 um, dt = 1e-7 s, eps = 0.5 um,
-- a1 = a2 = a3 = 3.5e-3 dag um^3 s^-2, b3 = 0.8 dag um s^-2, free ends,
-- mu = 8.9e-8 dag um^-1 s^-1 (reading 1).
--   rodlab run scenarios/thesis/table_4_5.lua values=0.4
local thesis = require("rodlab.thesis")
local published = require("rodlab.published")
return thesis.relax_sweep {
  id = "table_4_5", title = "Table 4.5: shear moduli b1 = b2",
  vary = { "b1", "b2" }, scale = 1,
  published = published.table_4_5,
}
