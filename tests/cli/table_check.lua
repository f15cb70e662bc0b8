-- rodlab run table_check.lua table=NAME.h5 id=table_4_X [values=v,v,...]:
-- exit 0 if the results table of that thesis table's sweep has one case
-- per value (default: every value the thesis prints), in order, each
-- stopped at the criterion with the published step count
-- (lua/rodlab/published.lua) as completed steps + 1; else 1 with the first
-- difference.
local published = require("rodlab.published")
local id = rodlab.arg("id")
local want = published[id] or error("no published table '" .. id .. "'", 0)
local values = require("rodlab.thesis").list("values", table.concat(want.values, ","))
local param = ({ table_4_3 = "a", table_4_4 = "a3", table_4_5 = "b", table_4_6 = "b3" })[id]
local f <close> = rodlab.open(rodlab.arg("table"))
local col = {}
-- the numeric columns (a failed case has nan in its results)
for _, name in ipairs { param, "steps", "thesis_steps", "stopped" } do col[name] = f:read("/" .. name) end
local function fail(msg) io.stderr:write(msg, "\n") os.exit(1) end
if #col[param] ~= #values then fail(string.format("%d cases, want %d", #col[param], #values)) end
for i, v in ipairs(values) do
  local printed = published.steps(want, v)
  if col[param][i] ~= v then fail(string.format("case %d: %s = %s, want %s", i, param, col[param][i], v)) end
  if col.stopped[i] ~= 1 then fail(string.format("case %d (%s = %g): did not stop at the criterion", i, param, v)) end
  if col.thesis_steps[i] ~= printed or col.steps[i] + 1 ~= printed then
    fail(string.format("case %d (%s = %g): %s completed, thesis convention %s, published %s", i, param, v,
      col.steps[i], col.thesis_steps[i], printed))
  end
end
print(string.format("%s: %d cases as published", id, #values))
