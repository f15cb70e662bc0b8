-- Every number the thesis prints that rodlab compares its runs with, and
-- where it is printed. The thesis is the master's thesis "Study of whirling
-- instability" (Chapter 4, its simulations); cited without page numbers,
-- `where` names the table, or the section and the figure whose discussion
-- in the text states the value. Data only: the scenarios take
-- their targets from here and the report its comparisons, so each number
-- has this one home. Units: the thesis' (decagram, um, s): energies in
-- dag um^2 s^-2 = 10 fJ, which the thesis labels fJ (quoted as it prints them).
local published = {}

-- Section 4.1, Tables 4.3-4.6: steps to E <= 1e-2 (printed as "Time
-- (1e-7 s)") for each value of the varied modulus (a in 1e-3 dag um^3 s^-2,
-- b in dag um s^-2).
published.table_4_3 = { where = "Table 4.3", values = { 1.5, 3.5, 5.5, 9.5, 11.5 },
                        steps = { 4597, 5406, 5684, 5912, 6246 } }
published.table_4_4 = { where = "Table 4.4", values = { 1.5, 3.5, 5.5, 25.5, 27.5, 35.5, 37.5 },
                        steps = { 8217, 5406, 4214, 1836, 1878, 2214, 2071 } }
published.table_4_5 = { where = "Table 4.5", values = { 0.4, 0.8, 1.2 }, steps = { 5398, 5406, 5410 } }
published.table_4_6 = { where = "Table 4.6", values = { 0.4, 0.8, 1.2 }, steps = { 5414, 5406, 5403 } }

-- The steps a table prints for one value of its modulus, or nil.
function published.steps(tbl, value)
  for i, v in ipairs(tbl.values) do
    if v == value then return tbl.steps[i] end
  end
  return nil
end

-- Section 4.2.1, Table 4.7 (M = 150): twist kappa3 (Eq. 4.8, 1/um) and
-- expected turns q (Eq. 4.9) of Cases 1-3.
published.table_4_7 = { where = "Table 4.7", tau = { 0.9010, 0.9745, 5.7188 },
                        q = { 2.1509, 2.3264, 13.6525 } }

-- Case 3 "reaching and leveling off at approximately 0.15 fJ in 0.002 s".
published.case_3_energy = { where = "Section 4.2.1, on Fig. 4.6 (c)", energy = 0.15, t = 0.002 }

-- M = 250: Case 2 buckles "at around the 100th immersed boundary point",
-- Case 3 shows "five major loops".
published.fig_4_11 = { where = "Section 4.2.2, on Fig. 4.11", buckle_node = 100, loops = 5 }

-- Section 4.2.2, Table 4.8: the prescribed radii of Cases 4-6 (um).
published.table_4_8 = { where = "Table 4.8", radius = { [4] = 0.38, [5] = 0.73, [6] = 0.04 } }

-- Case 4: "we observe 4.5 turns"; Case 6 "has three major loops".
published.fig_4_8 = { where = "Section 4.2.2, on Fig. 4.8 (b) and 4.7 (b)", turns = 4.5, loops = 3 }

-- Section 4.3.1: period T (s) and swimming speed v (um/s) of Sims 1-10;
-- the direction of travel of Sims 8 and 9 is stated in the text.
published.wave_free = {
  { where = "Table 4.10", T = 0.001, v = 0.8 },
  { where = "Table 4.10", T = 4.19e-4, v = 0.273 },
  { where = "Table 4.10", T = 2.0944e-4, v = 0.1426 },
  { where = "Table 4.10", T = 1.0472e-4, v = 0.0106 },
  { where = "Table 4.11", T = 0.001, v = 1.8456 },
  { where = "Table 4.11", T = 0.001, v = 1e-4 },
  { where = "Table 4.11", T = 0.001, v = 22.7572 },
  { where = "Table 4.11", T = 3.2239e-4, v = 1442.2,
    dir = "-z", dir_where = "Section 4.3.1, on Fig. 4.20" },
  { where = "Table 4.13", T = 0.0064, v = 217.3348,
    dir = "+z", dir_where = "Section 4.3.1, on Fig. 4.21 (d)" },
  { where = "Table 4.13", T = 3.2239e-4, v = 1437.4 },
}

-- Sim 1's end nodes oscillate "at approximately the same amplitude 0.04" (um).
published.sim_1_amplitude = { where = "Section 4.3.1, on Fig. 4.14 (c)", amplitude = 0.04 }

-- Table 4.12 (mu = 8.9e-5): swimming speed (um/s) and maximum energy
-- of its three columns.
published.table_4_12 = { where = "Table 4.12", v = { 1e-4, 0.0936, 0.0302 },
                         emax = { 1.7e-4, 1.7e-4, 3.3e-5 } }

-- Section 4.3.2, Tables 4.14-4.15: the periods (s) of Sims 11-16.
published.wave_tethered = {
  [11] = { where = "Table 4.14", T = 4.1888e-4 },
  [12] = { where = "Table 4.14", T = 2.0944e-4 },
  [13] = { where = "Table 4.14", T = 3.2239e-4 },
  [14] = { where = "Table 4.14", T = 6.4478e-4 },
  [15] = { where = "Table 4.15", T = 0.0065 },
  [16] = { where = "Table 4.15", T = 3.2239e-4 },
}

-- Sim 14: the mid-point amplitude "reaches 1.5 at maximum" (um); "in
-- Simulation 14, the rod has a total energy of approximately 0.035 fJ
-- whereas in Simulation 16 ... approximately 0.14 fJ".
published.sim_14 = { where = "Section 4.3.2, on Fig. 4.25 (e) and 4.26 (h)", amplitude = 1.5, energy = 0.035 }
published.sim_16 = { where = "Section 4.3.2, on Fig. 4.26 (h)", energy = 0.14 }

-- Sim 13 "has an energy that is approximately twice as much as the free
-- rod in Simulation 8".
published.sim_13_over_8 = { where = "Section 4.3.2, on Fig. 4.24 (d)", ratio = 2 }

return published
