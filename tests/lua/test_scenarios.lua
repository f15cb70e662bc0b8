-- The thesis' Tables 4.3-4.6 step counts (scenarios/thesis/table_4_*.lua,
-- each a sweep), asserted against the published numbers under the
-- documented convention: thesis steps = completed steps + 1. Table 4.4's
-- a3 = 35.5e-3 entry (2214) is the known exception: we assert that our
-- count sits between its neighbours a3 = 27.5e-3 and 37.5e-3 (the
-- published one does not) and print the difference. The rows come from the
-- sweeps' results tables, which must hold one done case per printed value.
-- Each returns its files. Also the report's verdicts and its data file.
-- Runs under `rodlab run` (ctest), ~5 s.
local scenario = require("rodlab.scenario")
local published = require("rodlab.published")
local report = require("rodlab.report")
local T = require("rodlab.testing").new("test_scenarios")
local root = scenario.root()

local exception = { table_4_4 = { [35.5] = true } }
for _, id in ipairs { "table_4_3", "table_4_4", "table_4_5", "table_4_6" } do
  local res = scenario.run(root .. "/scenarios/thesis/" .. id .. ".lua", { outdir = "test_scenarios_runs" })
  local t = res.table
  T.check(t.path == "test_scenarios_runs/" .. id .. ".h5" and t.counts.done == #published[id].values,
    id .. ": one done case per printed value in " .. tostring(t.path))
  T.check(res.files[1] == t.path and res.files[2] == t.csv and #res.files == 2 + #res.runs
    and res.files[3] == res.runs[1].path and io.open(res.files[3]) ~= nil,
    id .. ": returns its files, the results table's and each case's: " .. table.concat(res.files, ", "))
  local by_value = {}
  for i, run in ipairs(res.runs) do
    local row = res.rows[i]
    by_value[run.value] = run
    T.check(run.status == "done" and run.stopped == 1 and run.thesis_steps == run.steps + 1,
      id .. " " .. row.label .. " reached the criterion")
    if exception[id] and exception[id][run.value] then
      print(string.format("%s %s: ours %d (completed %d + 1), thesis %d, difference %d (known exception)",
        id, row.label, row.ours, run.steps, row.thesis, row.ours - row.thesis))
    else
      T.check(row.ours == row.thesis and row.thesis == published.steps(published[id], run.value),
        string.format("%s %s: ours %s, thesis %d", id, row.label, tostring(row.ours), row.thesis))
    end
  end
  if id == "table_4_4" then
    local lo, mid, hi = by_value[27.5], by_value[35.5], by_value[37.5]
    T.check(lo.steps < mid.steps and mid.steps < hi.steps,
      "a3 = 35.5e-3 lies between its neighbours' step counts")
  end
end

-- the report's verdicts: step counts exact, periods at the printed digits,
-- the rest within a relative tolerance
local function verdict(row) return (report.verdict(row)) end
T.check(verdict { thesis = 5406, ours = 5406, compare = "exact" } == "reproduced", "exact: equal")
T.check(verdict { thesis = 2214, ours = 2050, compare = "exact" } == "differs", "exact: one step off differs")
T.check(verdict { thesis = 3.2239e-4, ours = 3.22392e-4, compare = "sig" } == "reproduced",
  "sig: equal at the 5 printed digits")
T.check(verdict { thesis = 3.2239e-4, ours = 3.2245e-4, compare = "sig" } == "differs", "sig: the 5th digit differs")
T.check(verdict { thesis = 1, ours = 1.09, compare = "rel:0.1" } == "reproduced"
  and verdict { thesis = 1, ours = 1.11, compare = "rel:0.1" } == "differs", "rel:0.1 inside and outside")
T.check(verdict { thesis = 1, compare = "rel:0.1" } == "not obtained", "no number of ours: not obtained")
T.check(verdict { ours = 1, compare = "exact" } == "qualitative" and verdict { thesis = 1, ours = 1, compare = "none" }
  == "qualitative", "no thesis number, or compare = none: qualitative")
T.check(verdict { thesis = "-z", ours = "-z", compare = "exact" } == "reproduced", "a direction compares as text")

-- the data file gives back every value, of the same subtype
local data = { tenth = 0.1, count = 3, three = 3.0, inf = 1 / 0, text = "a\nb", list = { 1, 2.5 }, ["end"] = true }
report.write_data("test_scenarios_data.lua", data)
local back = report.load("test_scenarios_data.lua")
T.check(back.tenth == 0.1 and math.type(back.count) == "integer" and math.type(back.three) == "float"
  and back.inf == 1 / 0 and back.text == "a\nb" and back.list[2] == 2.5 and #back.list == 2 and back["end"] == true,
  "the data file's values read back as written")
local ok, err = pcall(report.write_data, "test_scenarios_data.lua", { runs = { { sim = print } } })
T.check(not ok and tostring(err):find("data.runs[1].sim is a function", 1, true),
  "a value a data file cannot hold is named: " .. tostring(err))
T.report()
