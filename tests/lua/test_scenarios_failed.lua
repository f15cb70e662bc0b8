-- The report with scenarios that fail: each is shown as failed with its
-- message, the readings that need it say so, and the rest of the report is
-- written, with links to the figures relative to it. Also the checks of thesis.row and the published data. ~10 s.
local report = require("rodlab.report")
local thesis = require("rodlab.thesis")
local published = require("rodlab.published")
local T = require("rodlab.testing").new("test_scenarios_failed")

local out = report.run {
  jobs = { { "table_4_3", { values = "3.5", every = 100 } },
           { "table_4_4", { nonsense = 1 } },
           { "no_such_scenario" } },
  output = "report_failed/REPRODUCTION.md", figdir = "figures_failed", rundir = "runs_failed",
}
local f <close> = assert(io.open(out, "r"))
local text = f:read("a")
local function has(s) return text:find(s, 1, true) ~= nil end
T.check(has("| a1 = a2 = 0.0035 | steps to E <= 0.01 dag um^2 s^-2 (completed + 1) | 5406 | Table 4.3 | 5406 |"),
  "the scenario that ran has its rows")
T.check(has("## table_4_4\n\nFailed: ") and has("nonsense"), "a scenario given an unknown parameter is shown as failed")
T.check(has("## no_such_scenario\n\nFailed: ") and has("no_such_scenario.lua"),
  "a missing scenario is shown as failed, naming its file")
T.check(has("### Reading 1: the viscosity of the free-rod and wave runs\n\nNot settled in this report: needs the runs of table_4_4"),
  "a reading without its runs says which are missing")
T.check(has("| table_4_4 | ") and has("| failed: "), "the wall-time table lists the failure")
T.check(has("## Figures") and has("(../figures_failed/fig4_2_thirds.png)"),
  "the figures after the failures are still drawn, linked relative to the report")

-- thesis.row: named fields, checked
local row = thesis.row { label = "x", quantity = "q", thesis = 1, ours = 1, compare = "rel:0.1" }
T.check(row.label == "x" and row.compare == "rel:0.1", "thesis.row returns its fields")
local ok, err = pcall(function() local r = thesis.row { label = "x", quantitiy = "q" }; return r end)
T.check(not ok and err:find("unknown field 'quantitiy'", 1, true) and err:find("test_scenarios_failed.lua:", 1, true),
  "thesis.row names an unknown field and the caller's line: " .. tostring(err))
ok, err = pcall(thesis.row, { label = "x", compare = "rel:" })
T.check(not ok and err:find("compare = 'rel:'", 1, true), "thesis.row rejects a bad compare: " .. tostring(err))
ok, err = pcall(thesis.row, { label = 3 })
T.check(not ok and err:find("field 'label' must be a string", 1, true), "thesis.row checks field types: " .. tostring(err))

-- the published data: one value per column, and the lookup by value
for _, id in ipairs { "table_4_3", "table_4_4", "table_4_5", "table_4_6" } do
  local t = published[id]
  T.check(#t.values == #t.steps and t.where, id .. ": one printed count per value, and where")
end
T.check(published.steps(published.table_4_4, 35.5) == 2214, "published.steps finds a value's count")
T.check(published.steps(published.table_4_4, 36) == nil, "published.steps of a value the table lacks is nil")
T.report()
