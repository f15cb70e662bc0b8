-- The reproduction report, in two steps. collect runs the thesis scenarios
-- in this process (rodlab.scenario; the jobs are data, rodlab.report_jobs),
-- draws the figures from the HDF5 files the scenarios return, settles the
-- readings with the runs' own numbers (rodlab.report_readings) and writes
-- all it found as one plain Lua table, the data file beside the report
-- (rodlab.report_data). render (rodlab.report_render) turns a data file
-- into docs/REPRODUCTION.md, so a report can be rendered again without
-- running anything. Nothing here is a result: every number comes from a run
-- of collect or from rodlab.published. A scenario that fails is shown as
-- failed, and the report goes on.
local rodlab = require("rodlab")
local scenario = require("rodlab.scenario")
local helix = require("rodlab.helix")
local thesis = require("rodlab.thesis")
local plot = require("rodlab.plot")
local readings = require("rodlab.report_readings")
local jobs = require("rodlab.report_jobs")
local datafile = require("rodlab.report_data")
local render = require("rodlab.report_render")

local report = {}

report.render, report.verdict = render.render, render.verdict
report.write_data, report.load = datafile.write, datafile.load
report.relax_series = readings.relax_series

local function exists(path)
  local f <close> = io.open(path, "r")
  return f ~= nil
end

local function mkdir(dir)
  local ok, err = rodlab.mkdir(dir)
  if not ok then error("report: cannot make " .. dir .. ": " .. err, 3) end
end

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
                 figdir = "/" .. table.concat(render.components(figdir), "/"), units = {}, jobs = todo,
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
  for _, key in ipairs(jobs.readings) do
    local okr, d = pcall(readings[key], R, a3)
    data.readings[key] = okr and { data = d } or { error = tostring(d) }
  end
  data.comparisons = readings.comparisons(R)
  data.date, data.wall = os.date("!%Y-%m-%d %H:%M UTC"), thesis.now() - start
  report.write_data(file, data)
  return data, file
end

-- collect, then render: opts as collect's, the report to opts.output.
-- Returns the report's path and the data file's.
function report.run(opts)
  opts = opts or {}
  local data, file = report.collect(opts)
  return report.render(data, opts.output), file
end

return report
