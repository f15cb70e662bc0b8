-- The reproduction report's render (rodlab.report): the markdown of a
-- report from its data (rodlab.report_data) alone, running nothing. Every
-- row is compared with the thesis here (verdict); the prose is the
-- templates of rodlab.report_text, chosen and filled from the data.
local rodlab = require("rodlab")
local analysis = require("rodlab.analysis")
local scenario = require("rodlab.scenario")
local datafile = require("rodlab.report_data")
local jobs = require("rodlab.report_jobs")
local text = require("rodlab.report_text")

local render = {}

local function fmt(v)
  if v == nil then return "-" end
  if type(v) ~= "number" then return tostring(v) end
  if v == math.floor(v) and math.abs(v) < 1e7 then return string.format("%d", v) end
  return string.format("%.4g", v)
end

-- A published number as the thesis prints it: the fewest digits that give
-- it back, small numbers as 3.2239e-4.
local function as_printed(v)
  local form = (v ~= 0 and math.abs(v) < 1e-3) and "e" or "g"
  for digits = 1, 17 do
    local s = string.format("%." .. (form == "e" and digits - 1 or digits) .. form, v)
    if tonumber(s) == v then return (s:gsub("e([-+])0*(%d)", "e%1%2"):gsub("e%+", "e")) end
  end
  return tostring(v)
end

-- A template of rodlab.report_text filled from the tables given: a name's
-- first part is looked up in each in turn.
local function fill(template, ...)
  local tables = { ... }
  return (template:gsub("{([%w_.]+):?([^}]*)}", function(path, how)
    local first, rest = path:match("^([^.]+)%.?(.*)$")
    local x
    for _, t in ipairs(tables) do
      x = t[tonumber(first) or first]
      if x ~= nil then break end
    end
    for key in rest:gmatch("[^.]+") do x = type(x) == "table" and x[tonumber(key) or key] or nil end
    if how == "" then return fmt(x) end
    if how == "printed" then return as_printed(x) end
    return string.format(how, x)
  end))
end

-- Verdict of one row (thesis.row) and its relative difference as shown:
-- compare "exact", "sig", "rel:x" or "none" (qualitative).
function render.verdict(row)
  if row.ours == nil then return "not obtained", "" end
  if row.thesis == nil or row.compare == "none" then return "qualitative", "" end
  if type(row.thesis) ~= "number" or type(row.ours) ~= "number" then
    return row.thesis == row.ours and "reproduced" or "differs", ""
  end
  local rd = analysis.reldiff(row.ours, row.thesis)
  local rds = string.format("%+.2g%%", 100 * rd)
  if row.compare == "exact" then return row.ours == row.thesis and "reproduced" or "differs", rds end
  if row.compare == "sig" then
    -- equal when ours is rounded to the significant digits the thesis printed
    local digits = #(string.format("%.10e", row.thesis):match("^%-?([%d.]+)e"):gsub("%.", ""):gsub("0+$", ""))
    local rounded = tonumber(string.format("%." .. math.max(digits - 1, 0) .. "e", row.ours))
    return rounded == tonumber(string.format("%." .. math.max(digits - 1, 0) .. "e", row.thesis))
      and "reproduced" or "differs", rds .. string.format(" (at the %d printed digits)", digits)
  end
  local tol = tonumber(tostring(row.compare):match("^rel:(.*)$"))
  if not tol then return "qualitative", rds end
  return math.abs(rd) <= tol and "reproduced" or "differs",
    rds .. string.format(" (tolerance %g%%)", 100 * tol)
end

-- The one renderer of comparison rows: a markdown table written through
-- line. A row that differs shows its why, else `why`.
local function render_rows(line, rows, why)
  line(text.rows_head)
  line(text.rows_rule)
  for _, row in ipairs(rows) do
    local v, rd = render.verdict(row)
    local reason = row.why or why
    if v == "differs" and reason then v = "differs: " .. reason end
    line(string.format("| %s | %s | %s | %s | %s | %s | %s | %s |", row.label, row.quantity, fmt(row.thesis),
      row.where or "", fmt(row.ours), rd, v, row.note or ""))
  end
end

---------------------------------------------------------------------------
-- Paths.

-- The components of path, made absolute against the working directory and
-- lexically normalised.
function render.components(path)
  if path:sub(1, 1) ~= "/" then
    local p <close> = assert(io.popen("pwd", "r"))
    path = p:read("l") .. "/" .. path
  end
  local parts = {}
  for part in path:gmatch("[^/]+") do
    if part == ".." then parts[#parts] = nil
    elseif part ~= "." then parts[#parts + 1] = part end
  end
  return parts
end

-- The path of `target` relative to the directory holding `file`.
local function link_path(file, target)
  local from, to = render.components(file), render.components(target)
  from[#from] = nil
  local i = 1
  while from[i] and from[i] == to[i] do i = i + 1 end
  local out = {}
  for _ = i, #from do out[#out + 1] = ".." end
  for j = i, #to do out[#out + 1] = to[j] end
  return #out > 0 and table.concat(out, "/") or "."
end

-- A failure's message on one line.
local function oneline(msg) return (tostring(msg):gsub("\n", " ")) end

-- The prose of each reading from its data d: line(s) writes a line, ctx
-- holds the units (U).
local prose = {}

function prose.viscosity(d, line, ctx)
  local t = text.viscosity
  line(fill(t.tables, d, ctx))
  if not d.waves then return end
  line(t.waves)
  line(fill(t.head, ctx))
  line(t.rule)
  local function amp(r)
    if not r then return t.no_run end
    return r.unstable and t.unstable_amp or fill(t.amp, r.amp or {})
  end
  for _, w in ipairs(d.waves) do line(fill(t.row, { amp8 = amp(w.mu8), amp7 = amp(w.mu7) }, w)) end
  line("")
  line(fill(t.closer, d))
  if #d.unstable > 0 then line(fill(t.unstable, { list = table.concat(d.unstable, ", ") })) end
  if d.sim1 then line(fill(t.sim1, d)) end
  line(t.window)
end

function prose.tether(d, line, ctx)
  local t = text.tether
  for _, c in ipairs(d.cases) do line(fill(t.case, { change_pct = 100 * c.change }, c, d, ctx)) end
  line(fill(t.thesis, d))
  if d.a8_b then line(fill(t.a8_b, { a8_b_pct = 100 * d.a8_b }, d)) end
  if d.best then line(fill(t.best, d)) end
end

function prose.helix(d, line)
  local t = text.helix
  line(fill(t.period, { which = d.matches and t.matches or t.neither }, d))
  if d.closer then line(fill(t.speed, d)) end
end

function prose.a3(d, line, ctx)
  local t = text.a3
  line(fill(t.ours, { neighbours = d.neighbours_ok and t.neighbours_ok or t.neighbours_not,
                      lies = d.ours_between and t.lies or t.lies_not,
                      printed_lies = d.printed_between and t.printed_lies or t.printed_lies_not }, d))
  for _, e in ipairs(d.ends) do line(fill(t.branch, { lo_e3 = e.lo * 1e3, hi_e3 = e.hi * 1e3 }, e)) end
  if #d.found > 0 then
    local list = {}
    for i, v in ipairs(d.found) do list[i] = fill(t.found_item, { a3_e3 = v * 1e3 }) end
    line(fill(t.found, { list = table.concat(list, t.found_sep) }, d, ctx))
  else
    line(fill(t.none, d))
  end
  line(fill(t.crossings, { so = d.crossings == 1 and t.once or t.again }, d))
end

-- Writes the report of `data` (a table of collect, or a data file's path)
-- to out (default docs/REPRODUCTION.md), its figure links relative to out.
-- Returns out.
function render.render(data, out)
  local name = type(data) == "string" and data or "the data"
  if type(data) == "string" then data = datafile.load(data) end
  for _, key in ipairs { "mode", "units", "jobs", "sections", "readings", "comparisons", "series", "figures" } do
    if data[key] == nil then error(name .. ": not a report's data (no field '" .. key .. "')", 2) end
  end
  out = out or (scenario.root() .. "/docs/REPRODUCTION.md")
  local dir = out:match("^(.+)/[^/]*$") or "."
  local ok, err = rodlab.mkdir(dir)
  if not ok then error("report: cannot make " .. dir .. ": " .. err, 2) end
  local ctx = { U = data.units }
  local L = {}
  local function line(s) L[#L + 1] = s end
  line(text.title)
  line("")
  line(fill(text.generated, { flag = text.flag[data.mode], mode_note = text.mode_note[data.mode] }, data))
  line("")
  line(fill(text.units, ctx))
  line("")
  line(text.conventions)
  line("")
  line(text.readings_heading)
  line("")
  for _, key in ipairs(jobs.readings) do
    line(fill(text.reading_heading, text[key]))
    local r = data.readings[key]
    local ok, err = r.data ~= nil, r.error
    if ok then ok, err = pcall(prose[key], r.data, line, ctx) end
    if not ok then line(fill(text.not_settled, { error = oneline(err) })) end
    line("")
  end
  for _, s in ipairs(data.sections) do
    line(fill(text.section, s))
    line("")
    if s.error then
      line(fill(text.failed, { error = oneline(s.error) }))
    else
      render_rows(line, s.rows, text.section_why[s.key])
      line("")
      line(fill(text.section_wall, s))
    end
    line("")
  end
  if #data.comparisons > 0 then
    line(text.comparisons)
    line("")
    render_rows(line, data.comparisons)
    line("")
  end
  local skipped = {}
  for _, j in ipairs(data.jobs) do
    if not j.runs then
      skipped[#skipped + 1] = fill(text.not_run_item, { what = j.what or j.key,
        minutes = j.estimate and string.format("%.0f", j.estimate / 60) or text.unknown }, j)
    end
  end
  if #skipped > 0 then
    line(text.not_run)
    line("")
    for _, s in ipairs(skipped) do line(s) end
    line("")
  end
  line(text.figures)
  line("")
  local link = link_path(out, data.figdir)
  if data.series.error then
    line(fill(text.series_failed, { error = oneline(data.series.error) }))
  else
    line(fill(text.series, data.series))
    line("")
    line(fill(text.series_figures, { link = link }))
    line("")
    line(text.series_note)
  end
  line("")
  for _, f in ipairs(data.figures) do line(fill(text.figure, { link = link }, f)) end
  line("")
  line(text.walls)
  line("")
  line(text.walls_head)
  line(text.walls_rule)
  for _, j in ipairs(data.jobs) do
    if j.runs then
      line(fill(text.walls_row, { status = j.error and fill(text.failed_status, { error = oneline(j.error) })
                                           or text.ok }, j))
    end
  end
  line("")
  line(fill(text.cost, { cost = data.step_cost and string.format("%.1f", data.step_cost * 1e6) or text.unknown },
    data))
  local f <close> = assert(io.open(out, "w"))
  f:write(table.concat(L, "\n"), "\n")
  return out
end

return render
