-- rodlab report [--quick | --long] [-o FILE.md] [--figures DIR] [--runs DIR]
-- rodlab report --render-only DATA.lua [-o FILE.md]
-- Runs the thesis scenarios and regenerates docs/REPRODUCTION.md and
-- docs/figures/ (lua/rodlab/report.lua). --quick: the short runs CI can
-- afford (1-2 min); default: all but the two 2e6-step runs (Sims 9, 14);
-- --long: those too. HDF5 files of the runs go to --runs (default runs/).
-- The report links to the figures relative to its own directory; its data
-- go to report-data.lua beside it, which --render-only renders again
-- without running anything.
local report = require("rodlab.report")
local usage = "usage: rodlab report [--quick | --long] [-o FILE.md] [--figures DIR] [--runs DIR]\n" ..
              "       rodlab report --render-only DATA.lua [-o FILE.md]"
local opts = {}
-- A mistake on the command line: the message and the usage, exit status 2, no traceback.
local function usage_error(msg)
  io.stderr:write("rodlab: ", msg, "\n", usage, "\n")
  os.exit(2)
end
local value_of = { ["-o"] = "output", ["--figures"] = "figdir", ["--runs"] = "rundir", ["--render-only"] = "data" }
local i = 1
while i <= #arg do
  local a = arg[i]
  if a == "--quick" then opts.mode = "quick"
  elseif a == "--long" then opts.mode = "long"
  elseif value_of[a] then
    opts[value_of[a]] = arg[i + 1] or usage_error("report: " .. a .. " needs a value")
    i = i + 1
  elseif a == "-h" or a == "--help" then print(usage) return
  else usage_error("report: unknown argument '" .. a .. "'") end
  i = i + 1
end
if opts.data then
  for _, o in ipairs { "mode", "figdir", "rundir" } do
    if opts[o] then usage_error("report: --render-only runs nothing: it takes only -o") end
  end
  local ok, out = pcall(report.render, opts.data, opts.output)
  if not ok then
    io.stderr:write("rodlab: report: --render-only: ", tostring(out), "\n")
    os.exit(1)
  end
  print("wrote " .. out)
else
  print("wrote " .. (report.run(opts)))
end
