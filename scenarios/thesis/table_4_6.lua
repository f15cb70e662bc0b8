-- Thesis Section 4.1, Table 4.6, Fig. 4.4 (f): the relaxation of Section 4.1
-- (free straight rod, Omega = (1, 0, pi/2) um^-1) with the stretch modulus
-- b3 varied: 0.4, 0.8, 1.2 dag um s^-2. Reported: steps until total energy
-- <= 1e-2 (thesis units, 10 fJ), as completed steps + 1 (the thesis' iStep
-- convention).
-- Other parameters: n = 100, ds = 0.1 um, dt = 1e-7 s, eps = 0.5 um,
-- a1 = a2 = a3 = 3.5e-3 dag um^3 s^-2, b1 = b2 = 0.8 dag um s^-2, free ends,
-- mu = 8.9e-8 dag um^-1 s^-1 (reading 1).
-- A sweep over b3, as table_4_3.lua describes: cases
-- OUTDIR/table_4_6/table_4_6_V.h5, results table OUTDIR/table_4_6.h5 and
-- .csv, the same serially, with --jobs N or mpirun.
--   rodlab run scenarios/thesis/table_4_6.lua values=1.2
local thesis = require("rodlab.thesis")
local published = require("rodlab.published")
local T = { id = "table_4_6", title = "Table 4.6: stretch modulus b3", param = "b3", vary = { "b3" },
            scale = 1, published = published.table_4_6 }
local P = thesis.table_params(T)
local t0 = thesis.now()
local t = rodlab.sweep {
  params = { b3 = thesis.list("values", table.concat(T.published.values, ",")) },
  output = P.output,
  name = function(p) return T.id .. "_" .. tostring(p.b3) end,
  resume = P.resume,
  unkeyed = { "resume", "values" }, -- they change no case's result
  run = function(p, out) return thesis.table_case(P, T, p.b3, out) end,
}
return thesis.table_result(T, P, t, thesis.now() - t0)
