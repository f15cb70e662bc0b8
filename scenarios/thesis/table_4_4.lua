-- Thesis Section 4.1, Table 4.4, Fig. 4.4 (c), (d): the relaxation of
-- Section 4.1 (free straight rod, Omega = (1, 0, pi/2) um^-1) with the twist
-- modulus a3 varied: 1.5, 3.5, 5.5, 25.5, 27.5, 35.5, 37.5 (x1e-3
-- dag um^3 s^-2). Reported: steps until total energy <= 1e-2 (thesis
-- units, 10 fJ), as completed steps + 1 (the thesis' iStep convention). The
-- a3 = 35.5e-3 entry (2214) is the one that does not reproduce under any
-- reading (model.md; we get 2049 + 1).
-- Other parameters: n = 100, ds = 0.1 um, dt = 1e-7 s, eps = 0.5 um,
-- a1 = a2 = 3.5e-3 dag um^3 s^-2, b1 = b2 = b3 = 0.8 dag um s^-2, free ends,
-- mu = 8.9e-8 dag um^-1 s^-1 (reading 1: the printed 8.9e-7 gives ten times
-- the thesis' times).
-- A sweep over a3 (in units of 1e-3, as printed), as table_4_3.lua
-- describes: cases OUTDIR/table_4_4/table_4_4_V.h5, results table
-- OUTDIR/table_4_4.h5 and .csv, the same serially, with --jobs N or mpirun.
--   rodlab run scenarios/thesis/table_4_4.lua values=27.5,35.5,37.5
local thesis = require("rodlab.thesis")
local published = require("rodlab.published")
local T = { id = "table_4_4", title = "Table 4.4: twist modulus a3", param = "a3", vary = { "a3" },
            scale = 1e-3, published = published.table_4_4 }
local P = thesis.table_params(T)
local t0 = thesis.now()
local t = rodlab.sweep {
  params = { a3 = thesis.list("values", table.concat(T.published.values, ",")) },
  output = P.output,
  name = function(p) return T.id .. "_" .. tostring(p.a3) end,
  resume = P.resume,
  unkeyed = { "resume", "values" }, -- they change no case's result
  run = function(p, out) return thesis.table_case(P, T, p.a3, out) end,
}
return thesis.table_result(T, P, t, thesis.now() - t0)
