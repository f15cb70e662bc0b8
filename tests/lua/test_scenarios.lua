-- The thesis' Tables 4.3-4.6 step counts (scenarios/thesis/table_4_*.lua,
-- each a sweep), asserted against the published numbers under the
-- documented convention: thesis steps = completed steps + 1. Table 4.4's
-- a3 = 35.5e-3 entry (2214) is the known exception: we assert that our
-- count sits between its neighbours a3 = 27.5e-3 and 37.5e-3 (the
-- published one does not) and print the difference. The rows come from the
-- sweeps' results tables, which must hold one done case per printed value.
-- Runs under `rodlab run` (ctest), ~5 s.
local scenario = require("rodlab.scenario")
local published = require("rodlab.published")
local T = require("rodlab.testing").new("test_scenarios")
local root = scenario.root()

local exception = { table_4_4 = { [35.5] = true } }
for _, id in ipairs { "table_4_3", "table_4_4", "table_4_5", "table_4_6" } do
  local res = scenario.run(root .. "/scenarios/thesis/" .. id .. ".lua", { outdir = "test_scenarios_runs" })
  local t = res.table
  T.check(t.path == "test_scenarios_runs/" .. id .. ".h5" and t.counts.done == #published[id].values,
    id .. ": one done case per printed value in " .. tostring(t.path))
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
T.report()
