-- The reproduction report, in two steps. collect runs the thesis scenarios
-- in this process (rodlab.scenario; the jobs are data, rodlab.report_jobs),
-- draws the figures from the HDF5 files the scenarios return, settles the
-- readings with the runs' own numbers (rodlab.report_readings) and writes
-- all it found as one plain Lua table, the data file beside the report.
-- render turns a data file into docs/REPRODUCTION.md: it compares every row
-- with the thesis (verdict) and fills the prose of rodlab.report_text, so a
-- report can be rendered again without running anything. Nothing here is a
-- result: every number comes from a run of collect or from rodlab.published.
-- A scenario that fails is shown as failed, and the report goes on.
local rodlab = require("rodlab")
local scenario = require("rodlab.scenario")
local analysis = require("rodlab.analysis")
local helix = require("rodlab.helix")
local thesis = require("rodlab.thesis")
local plot = require("rodlab.plot")
local readings = require("rodlab.report_readings")
local jobs = require("rodlab.report_jobs")
local text = require("rodlab.report_text")

local report = {}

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
function report.verdict(row)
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
    local v, rd = report.verdict(row)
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
local function components(path)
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
  local from, to = components(file), components(target)
  from[#from] = nil
  local i = 1
  while from[i] and from[i] == to[i] do i = i + 1 end
  local out = {}
  for _ = i, #from do out[#out + 1] = ".." end
  for j = i, #to do out[#out + 1] = to[j] end
  return #out > 0 and table.concat(out, "/") or "."
end

local function exists(path)
  local f <close> = io.open(path, "r")
  return f ~= nil
end

local function mkdir(dir)
  local ok, err = rodlab.mkdir(dir)
  if not ok then error("report: cannot make " .. dir .. ": " .. err, 3) end
end

---------------------------------------------------------------------------
-- The data file: a Lua chunk `return { ... }` of plain values. Floats are
-- written by %.17g and keep a point, so each reads back as the same
-- number of the same subtype and renders as it did.

local KEYWORDS = {}
for w in ("and break do else elseif end false for function goto if in local nil not or repeat return " ..
          "then true until while"):gmatch("%a+") do KEYWORDS[w] = true end

local function literal(v, indent, out, where)
  local t = type(v)
  if math.type(v) == "integer" then out[#out + 1] = string.format("%d", v)
  elseif t == "number" then
    local s = v ~= v and "0/0" or v == math.huge and "1/0" or v == -math.huge and "-1/0"
      or string.format("%.17g", v)
    out[#out + 1] = s:find("[.e/]") and s or s .. ".0"
  elseif t == "string" then out[#out + 1] = string.format("%q", v)
  elseif t == "boolean" then out[#out + 1] = tostring(v)
  elseif t == "table" then
    local n, keys = #v, {}
    for k in pairs(v) do
      if not (math.type(k) == "integer" and k >= 1 and k <= n) then keys[#keys + 1] = k end
    end
    table.sort(keys, function(a, b)
      if type(a) ~= type(b) then return type(a) == "number" end
      return a < b
    end)
    local inner = indent .. "  "
    out[#out + 1] = "{\n"
    for i = 1, n do
      out[#out + 1] = inner
      literal(v[i], inner, out, where .. "[" .. i .. "]")
      out[#out + 1] = ",\n"
    end
    for _, k in ipairs(keys) do
      out[#out + 1] = inner
      if type(k) == "string" and k:match("^[%a_][%w_]*$") and not KEYWORDS[k] then
        out[#out + 1] = k .. " = "
      else
        out[#out + 1] = "["
        literal(k, inner, out, where)
        out[#out + 1] = "] = "
      end
      literal(v[k], inner, out, where .. "." .. tostring(k))
      out[#out + 1] = ",\n"
    end
    out[#out + 1] = indent .. "}"
  else
    error(string.format("report: %s is a %s, which a data file cannot hold", where, t), 0)
  end
end

-- Writes data to path as Lua source.
function report.write_data(path, data)
  local out = { "-- The data of a reproduction report (lua/rodlab/report.lua): ",
                "`rodlab report --render-only FILE` renders it.\nreturn " }
  literal(data, "", out, "data")
  out[#out + 1] = "\n"
  local f <close> = assert(io.open(path, "w"))
  f:write(table.concat(out))
end

-- The data table of a data file, loaded with no access to anything.
function report.load(path)
  local chunk, err = loadfile(path, "t", {})
  if not chunk then error("report: " .. err, 2) end
  local ok, data = pcall(chunk)
  if not ok or type(data) ~= "table" then
    error("report: " .. path .. " is not a report's data file: " .. tostring(ok and data or data), 2)
  end
  return data
end

---------------------------------------------------------------------------
-- collect.

local RANK = { quick = 1, full = 2, long = 3 }

-- The jobs of `list` (default rodlab.report_jobs.list) for `mode`: each
-- with its key, scenario, parameters for that mode, and whether the mode runs it.
function report.jobs(mode, list)
  if not RANK[mode] then error("report: mode = '" .. tostring(mode) .. "': must be quick, full or long", 2) end
  local out = {}
  for _, j in ipairs(list or jobs.list) do
    local params = {}
    for k, v in pairs(j[2] or {}) do
      if type(v) == "table" then v = v[mode] or v.full end
      params[k] = v
    end
    out[#out + 1] = { key = j.key or j[1], scenario = j[1], params = params, reproduces = j.reproduces,
                      runs = RANK[j.mode or "quick"] <= RANK[mode], steps = j.steps, n = j.n, what = j.what }
  end
  return out
end

-- The first run of `runs` whose fields are those of `want`.
local function pick(runs, want)
  for _, r in ipairs(runs or {}) do
    local all = true
    for k, v in pairs(want) do all = all and r[k] == v end
    if all then return r end
  end
end

-- The figures of rodlab.report_jobs drawn from the runs' files (the paths
-- the scenarios return, those that exist), into figdir. Returns the list
-- of { name =, caption = } drawn.
local function figures(figdir, R)
  local made = {}
  local function draw(name, caption, fn)
    for _, ext in ipairs { "png", "svg" } do
      local ok, err = pcall(fn, figdir .. "/" .. name .. "." .. ext)
      if not ok then
        io.stderr:write("report: figure " .. name .. ": " .. tostring(err) .. "\n")
        return
      end
    end
    made[#made + 1] = { name = name, caption = caption }
  end
  for _, tb in ipairs(jobs.fig_4_4) do
    local id, label, component = tb[1], tb[2], tb[3]
    for _, what in ipairs { "total", component } do
      local files, labels = {}, {}
      for _, r in ipairs(R[id] and R[id].runs or {}) do
        if r.path and exists(r.path) then
          files[#files + 1], labels[#labels + 1] = r.path, string.format(label, tostring(r.value))
        end
      end
      if #files > 0 then
        draw("fig4_4_" .. id .. "_" .. what, "Fig. 4.4: " .. what .. " energy, " .. id:gsub("_", " "),
          function(out) return plot.compare(files, out, { what = what, labels = labels }) end)
      end
    end
  end
  for _, f in ipairs(jobs.figures) do
    local r = pick(R[f.job] and R[f.job].runs, f.run)
    if r and r.path and exists(r.path) then
      draw(f.name, f.caption, function(out) return plot[f.plot](r.path, out, f.opts) end)
    end
  end
  return made
end

local READINGS = { "viscosity", "tether", "helix", "a3" }

-- Runs the report's jobs (opts.jobs, default those of opts.mode: "quick",
-- "full" (default) or "long"), draws the figures into opts.figdir, and
-- writes the data to opts.data (default report-data.lua beside
-- opts.output). Returns the data and the data file's path.
function report.collect(opts)
  opts = opts or {}
  local mode = opts.mode or "full"
  local root = scenario.root()
  local out = opts.output or (root .. "/docs/REPRODUCTION.md")
  local figdir = opts.figdir or (root .. "/docs/figures")
  local rundir = opts.rundir or "runs"
  local file = opts.data or ((out:match("^(.+)/[^/]*$") or ".") .. "/report-data.lua")
  for _, dir in ipairs { figdir, rundir, out:match("^(.+)/[^/]*$") } do mkdir(dir) end
  local start = thesis.now()
  local todo = report.jobs(mode, opts.jobs)
  local R, failed = {}, {}
  for _, j in ipairs(todo) do
    if j.runs then
      io.stderr:write("report: " .. j.key .. "\n")
      local t0 = thesis.now()
      local ok, res = pcall(scenario.run, root .. "/scenarios/thesis/" .. j.scenario .. ".lua",
                            thesis.with({ outdir = rundir }, j.params))
      if ok then R[j.key] = res else
        failed[j.key] = tostring(res)
        io.stderr:write("report: " .. j.key .. " failed: " .. failed[j.key] .. "\n")
      end
      j.wall, j.error, j.files = thesis.now() - t0, failed[j.key], ok and res and res.files or nil
    end
  end
  local cost = readings.step_cost(R)
  local data = { mode = mode, rodlab = { version = rodlab.version, revision = rodlab.git_revision },
                 figdir = "/" .. table.concat(components(figdir), "/"), units = {}, jobs = todo,
                 step_cost = cost, readings = {}, sections = {} }
  for k, v in pairs(thesis.units) do data.units[k] = v end
  for _, j in ipairs(todo) do
    if not j.runs then j.estimate = cost and cost * j.steps * (j.n / 100) ^ 2 end
  end
  -- the sections: rodlab.report_jobs' order, then any other job in its own
  local order, known = {}, {}
  for i, key in ipairs(jobs.sections) do order[i], known[key] = key, true end
  for _, j in ipairs(todo) do
    if not known[j.key] then order[#order + 1], known[j.key] = j.key, true end
  end
  for _, key in ipairs(order) do
    local res = R[key]
    if res then
      data.sections[#data.sections + 1] = { key = key, title = res.title or key, rows = res.rows, wall = res.wall }
    elseif failed[key] then
      data.sections[#data.sections + 1] = { key = key, title = key, error = failed[key] }
    end
  end
  local a3 = readings.bisection()
  local ok, series = pcall(readings.relax_series, figdir)
  if ok then
    local S = thesis.section_4_1
    local r, h = helix.to_rh(math.sqrt(S.k1 ^ 2 + S.k2 ^ 2), S.k3)
    data.series = { steps = series.steps, t = series.t, radius = series.fit.radius, rise = series.fit.rise,
                    target_r = r, target_h = h }
  else
    data.series = { error = tostring(series) }
  end
  data.figures = figures(figdir, R)
  for _, key in ipairs(READINGS) do
    local okr, d = pcall(readings[key], R, a3)
    data.readings[key] = okr and { data = d } or { error = tostring(d) }
  end
  data.comparisons = readings.comparisons(R)
  data.date, data.wall = os.date("!%Y-%m-%d %H:%M UTC"), thesis.now() - start
  report.write_data(file, data)
  return data, file
end

---------------------------------------------------------------------------
-- render.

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
function report.render(data, out)
  if type(data) == "string" then data = report.load(data) end
  out = out or (scenario.root() .. "/docs/REPRODUCTION.md")
  mkdir(out:match("^(.+)/[^/]*$") or ".")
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
  for _, key in ipairs(READINGS) do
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

-- collect, then render: opts as collect's, the report to opts.output.
-- Returns the report's path and the data file's.
function report.run(opts)
  opts = opts or {}
  local data, file = report.collect(opts)
  return report.render(data, opts.output), file
end

report.relax_series = readings.relax_series

return report
