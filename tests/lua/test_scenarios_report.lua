-- `rodlab report --quick` as a test: the quick subset runs (about 1-2 min on
-- 2 cores), writes a report into this directory, and every Table 4.3-4.6
-- row appears in it with a verdict, its count that of the table's sweep.
local report = require("rodlab.report")
local published = require("rodlab.published")
local T = require("rodlab.testing").new("test_scenarios_report")

local out = report.run { mode = "quick", output = "REPRODUCTION_quick.md", figdir = "figures_quick",
                         rundir = "runs_quick" }
local f = assert(io.open(out, "r"))
local text = f:read("a")
f:close()
local rows, reproduced = 0, 0
for line in text:gmatch("[^\n]+") do
  if line:match("steps to E <=") then
    rows = rows + 1
    if line:match("| reproduced |") then reproduced = reproduced + 1 end
  end
end
local failures = {}
for msg in text:gmatch("\nFailed: ([^\n]*)") do failures[#failures + 1] = msg end
T.check(#failures == 0, "no scenario of the quick report failed: " .. table.concat(failures, "; "))
T.check(text:match("kappa1 = 5, free | min distance over the run") ~= nil,
  "the contact re-runs of Fig. 4.12 are in the report")
T.check(rows == 18, "18 rows of Tables 4.3-4.6, got " .. rows)
T.check(reproduced == 17, "17 of them reproduced (Table 4.4's a3 = 35.5e-3 is the known exception), got " .. reproduced)
-- the rows of Tables 4.3-4.6 come from the sweeps' results tables
for _, id in ipairs { "table_4_3", "table_4_4", "table_4_5", "table_4_6" } do
  local ok, t = pcall(rodlab.open, "runs_quick/" .. id .. ".h5")
  local steps = ok and t:read("/thesis_steps")
  local n = 0
  for _, v in ipairs(steps or {}) do
    if text:find("| " .. published[id].where .. " | " .. v .. " |", 1, true) then n = n + 1 end
  end
  T.check(steps and #steps > 0 and n == #steps, id .. ": every count of runs_quick/" .. id .. ".h5 is in a row")
  if ok then t:close() end
end
T.check(text:find("| a1 = a2 = 0.0035 | steps to E <= 0.01 dag um^2 s^-2 (completed + 1) | 5406 | Table 4.3 | 5406 |", 1, true) ~= nil,
  "Table 4.3's standard case: 5406")
T.check(text:match("### Reading 2") ~= nil, "the tether reading is discussed")
T.check(text:match("Not run in this report") ~= nil, "the long runs are listed as not run")
local fig = io.open("figures_quick/fig4_2_thirds.png", "rb")
T.check(fig ~= nil, "Fig. 4.2 energy per third drawn")
if fig then fig:close() end
T.report()
