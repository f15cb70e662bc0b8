-- rodlab plot FILE.h5 WHAT -o OUT [nodes=1,50,100] [axis=x] [times=0.001,0.002]
--   [time=0.002] [linear=true]
-- WHAT: energy, nodes, waveform, curvature, shape (lua/rodlab/plot.lua).
-- OUT ends in .png or .svg.
local plot = require("rodlab.plot")
local usage = "usage: rodlab plot FILE.h5 {energy|nodes|waveform|curvature|shape} -o OUT.png|OUT.svg"
  .. " [nodes=1,50] [axis=x|y|z] [times=t1,t2] [time=t] [linear=true]"
local file, what, out, opts = nil, nil, nil, {}
-- A mistake on the command line: the message and the usage, exit status 2, no traceback.
local function usage_error(msg)
  io.stderr:write("rodlab: ", msg, "\n", usage, "\n")
  os.exit(2)
end
local i = 1
while i <= #arg do
  local a = arg[i]
  if a == "-o" then
    out, i = arg[i + 1], i + 1
  elseif a == "-h" or a == "--help" then
    print(usage) return
  elseif a:find("=") then
    local k, v = a:match("^([%w_]+)=(.*)$")
    if k == "nodes" or k == "times" then
      local list = {}
      for item in v:gmatch("[^,]+") do list[#list + 1] = tonumber(item) or usage_error("plot: bad " .. k .. " '" .. v .. "'") end
      opts[k] = list
    elseif k == "time" then opts.time = tonumber(v)
    elseif k == "axis" then opts.axis = v
    elseif k == "linear" then opts.linear = v == "true"
    else usage_error("plot: unknown option '" .. a .. "'") end
  elseif not file then file = a
  elseif not what then what = a
  else usage_error("plot: unexpected argument '" .. a .. "'") end
  i = i + 1
end
if not file or not what or not out then usage_error("plot: needs FILE.h5, WHAT and -o OUT") end
local fn = plot.kinds[what] or usage_error("plot: unknown plot '" .. what .. "'")
print("wrote " .. fn(file, out, opts))
