-- Thesis Section 4.1, Table 4.3, Fig. 4.4 (a), (b): a free straight rod
-- (Eq. 4.1) with intrinsic Omega = (1, 0, pi/2) um^-1 relaxes to its helix;
-- the bending moduli a1 = a2 are varied: 1.5, 3.5, 5.5, 9.5, 11.5 (x1e-3
-- dag um^3 s^-2). Reported: the number of steps until the total energy is
-- at or below 1e-2 (thesis units, 10 fJ). The thesis prints completed
-- steps + 1 (its iStep tested the pre-update energy); we count completed
-- steps and add one to compare (standard case a = 3.5: 5405, printed 5406).
-- Other parameters (Tables 4.1, 4.2): M = n = 100 nodes, ds = 0.1 um,
-- dt = 1e-7 s, eps = 0.5 um, a3 = 3.5e-3 dag um^3 s^-2, b1 = b2 = b3 = 0.8
-- dag um s^-2, free ends. Viscosity mu = 8.9e-8 dag um^-1 s^-1 (reading 1
-- of docs/REPRODUCTION.md: Table 4.1 prints 8.9e-7, which makes every time
-- ten times longer; 8.9e-8 reproduces the step counts).
--
-- A sweep (rodlab.sweep, docs/cli.md "Sweeps") over a = a1 = a2 in units of
-- 1e-3, as the table prints it: case a=V runs to OUTDIR/table_4_3/
-- table_4_3_V.h5 (a record every `every` = 500 steps), and the results
-- table is OUTDIR/table_4_3.h5 and .csv (columns case, name, a, status,
-- message, then bend, energy, radius, reason, rise, shear, steps, stopped,
-- stretch, t, thesis_steps, twist). Serially, as local processes or over MPI
-- ranks, the table is the same, byte for byte:
--   rodlab run scenarios/thesis/table_4_3.lua
--   rodlab run --jobs 2 scenarios/thesis/table_4_3.lua values=3.5,11.5 outdir=/tmp/t43
--   mpirun -n 2 rodlab run scenarios/thesis/table_4_3.lua     (an -DRL_MPI=ON build)
-- values=... restricts the cases; any standard parameter is an override
-- (mu=8.9e-7, method=bdf); resume=true keeps the cases already done (only
-- for a rerun with the same parameters); outdir="" puts the sweep in
-- ./table_4_3 and writes no HDF5 file of a case.
local thesis = require("rodlab.thesis")
local published = require("rodlab.published")
local T = { id = "table_4_3", title = "Table 4.3: bending moduli a1 = a2", param = "a", vary = { "a1", "a2" },
            scale = 1e-3, published = published.table_4_3 }
local P = thesis.table_params(T)
local t0 = thesis.now()
local t = rodlab.sweep {
  params = { a = thesis.list("values", table.concat(T.published.values, ",")) },
  output = P.output,
  name = function(p) return T.id .. "_" .. tostring(p.a) end,
  resume = P.resume,
  unkeyed = { "resume", "values" }, -- they change no case's result
  run = function(p, out) return thesis.table_case(P, T, p.a, out) end,
}
return thesis.table_result(T, P, t, thesis.now() - t0)
