-- `rodlab report --quick` as a test: the quick subset runs (about 1-2 min on
-- 2 cores), writes a report into this directory, and every Table 4.3-4.6
-- row appears in it with a verdict.
local report = require("rodlab.report")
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
T.check(rows == 18, "18 rows of Tables 4.3-4.6, got " .. rows)
T.check(reproduced == 17, "17 of them reproduced (Table 4.4's a3 = 35.5e-3 is the known exception), got " .. reproduced)
T.check(text:match("### Reading 2") ~= nil, "the tether reading is discussed")
T.check(text:match("Not run in this report") ~= nil, "the long runs are listed as not run")
local fig = io.open("figures_quick/fig4_2_thirds.png", "rb")
T.check(fig ~= nil, "Fig. 4.2 energy per third drawn")
if fig then fig:close() end
T.report()
