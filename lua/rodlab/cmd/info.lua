-- rodlab info FILE.h5 [FILE.h5 ...]
-- A one-screen summary of a run's output file (layout docs/output.md): the
-- program and script that wrote it, its parameters, the sim and each rod,
-- the records, why it stopped, and the energies at the first and last
-- record, each in the file's unit system (rodlab.units). A file that lacks
-- some of this (an older or a killed run, an
-- HDF5 file from elsewhere) gets what it has and a list of what is missing.
-- A file that cannot be opened: exit 1; a bad command line: exit 2.
local rodlab = require("rodlab")
local analysis = require("rodlab.analysis")

local usage = "usage: rodlab info FILE.h5 [FILE.h5 ...]"
local COMPONENTS = { "total", "bend", "twist", "shear", "stretch", "tether" }

-- Strings from the file as one printable line: control characters as \ddd.
local function printable(s)
  return (tostring(s):gsub("%c", function(c) return string.format("\\%03d", c:byte()) end))
end

local function num(v) return string.format("%g", v) end

-- An attribute that may hold one value or several, as a list.
local function list(v)
  if v == nil then return {} end
  return type(v) == "table" and v or { v }
end

local function nums(v, sep)
  local out = {}
  for i, x in ipairs(list(v)) do out[i] = num(x) end
  return table.concat(out, sep or ", ")
end

-- The lines describing one file; raises if it cannot be opened.
local function summary(path)
  local f <close> = rodlab.open(path)
  local L, missing = {}, {}
  local function line(label, text) L[#L + 1] = (string.format("%-11s %s", label, text):gsub(" +$", "")) end
  local function more(text) L[#L + 1] = (string.rep(" ", 12) .. text):gsub(" +$", "") end
  -- the members of a group, or nil if it is not one
  local function members(group)
    local ok, names, kinds = pcall(f.list, f, group)
    if not ok then return nil end
    local set = {}
    for _, name in ipairs(names) do set[name] = kinds[name] end
    return set
  end
  local root = members("/")
  local attrs = f:attrs("/")
  -- an attribute of the root, noted as missing if absent
  local function attr(name)
    if attrs[name] == nil then missing[#missing + 1] = name end
    return attrs[name]
  end
  local function dataset(name)
    local ok, v = pcall(f.read, f, name)
    if ok then return v end
    missing[#missing + 1] = name
  end

  line("file", printable(path))
  local version, rev, created = attr("rodlab_version"), attr("git_rev"), attr("created")
  if version or rev then
    line("written by", string.format("rodlab %s (git %s)%s", printable(version or "?"), printable(rev or "?"),
      created and ", " .. printable(created) or ""))
  end
  local script = attr("scenario_path")
  if script then line("scenario", script == "" and "(none: run in-process or from -e)" or printable(script)) end
  local cmd = attr("command_line")
  if cmd then line("command", printable(cmd)) end
  if root.params == "group" then
    local params, names = f:attrs("/params"), {}
    for k in pairs(params) do names[#names + 1] = k end
    table.sort(names)
    for i, k in ipairs(names) do names[i] = printable(k .. "=" .. tostring(params[k])) end
    line("parameters", #names > 0 and table.concat(names, " ") or "(none given)")
  else
    missing[#missing + 1] = "/params"
  end

  -- the unit labels of the file's system ("?" for a system this rodlab does not know)
  local system = analysis.units(f)
  local U = setmetatable({}, { __index = function(_, q) return system and system.label[q] or "?" end })
  local mu, eps, dt = attr("mu"), attr("eps"), attr("dt")
  local rods = {}
  for name, kind in pairs(root) do
    local k = math.tointeger(tonumber(name:match("^rod(%d+)$")))
    if k and kind == "group" then rods[#rods + 1] = k end
  end
  table.sort(rods)
  if mu or eps or dt or #rods > 0 then
    line("sim", string.format("mu = %s %s, eps = %s um, dt = %s s, %d rod(s)", mu and num(mu) or "?",
      U.viscosity, eps and num(eps) or "?", dt and num(dt) or "?", #rods))
  end
  for _, k in ipairs(rods) do
    local a = f:attrs("/rod" .. k)
    line("rod " .. k, string.format("n = %s, ds = %s um; a = %s %s, b = %s %s", a.n or "?",
      a.ds and num(a.ds) or "?", a.a1 and nums({ a.a1, a.a2, a.a3 }, " ") or "?", U.bending_modulus,
      a.b1 and nums({ a.b1, a.b2, a.b3 }, " ") or "?", U.force))
    local kind = a.omega_kind
    if kind == "const" then
      more("Omega const (" .. nums(a.omega) .. ") 1/um")
    elseif kind == "helical-wave" then
      more(string.format("Omega helical wave: kappa1 = %s, kappa2 = %s, tau = %s 1/um, sigma = %s um/s",
        num(a.kappa1), num(a.kappa2), num(a.tau), num(a.sigma)))
    elseif kind then
      more("Omega " .. printable(kind))
    else
      missing[#missing + 1] = "/rod" .. k .. " omega_kind"
    end
    local nodes, stiff, anchor = list(a.tether_node), list(a.tether_stiffness), list(a.tether_anchor)
    for j, node in ipairs(nodes) do
      more(string.format("tether at node %d, S = %s %s, anchor (%s) um", node, num(stiff[j]), U.stiffness,
        nums { anchor[3 * j - 2], anchor[3 * j - 1], anchor[3 * j] }))
    end
    if a.ntethers == 0 then more("no tether") end
  end

  local t, steps = dataset("/time"), dataset("/step")
  if t then
    local span = #t > 0 and string.format(", t = %s .. %s s", num(t[1]), num(t[#t])) or ""
    local range = steps and #steps > 0 and string.format(", steps %d .. %d", steps[1], steps[#steps]) or ""
    line("records", string.format("%d%s%s", #t, span, range))
    local recorded = attr("records")
    if recorded and recorded ~= #t then more(string.format("(the file says %d)", recorded)) end
  end
  local why, final = attr("stop_reason"), attr("final_step")
  if why then
    line("stopped", printable(why) .. (final and string.format(" (final step %d)", final) or ""))
    if why == "running" then more("(the run is going on, or was killed)") end
  end

  if root.energy == "group" and t and #t > 0 then
    local first, last = {}, {}
    for _, c in ipairs(COMPONENTS) do
      local v = dataset("/energy/" .. c)
      first[#first + 1] = string.format("%-11s", v and string.format("%.4g", v[1]) or "-")
      last[#last + 1] = string.format("%-11s", v and string.format("%.4g", v[#v]) or "-")
    end
    line("energy", system and string.format("in %s (%g J)", U.energy, system.si.energy) or "in ? (unknown unit system)")
    more(string.format("%-6s" .. string.rep("%-11s", #COMPONENTS), "", table.unpack(COMPONENTS)))
    more("first " .. table.concat(first))
    more("last  " .. table.concat(last))
  elseif root.energy ~= "group" then
    missing[#missing + 1] = "/energy"
  end
  if not root.time and #rods == 0 then
    line("note", "not a rodlab output file (no /time, no /rod1)")
  end
  if #missing > 0 then line("missing", table.concat(missing, ", ")) end
  return L
end

local files = {}
for _, a in ipairs(arg) do
  if a == "-h" or a == "--help" then
    print(usage .. "\nA one-screen summary of each run's output file: the program, the script and its\n"
      .. "parameters, the sim and its rods, the records, the stop reason, the first and last\n"
      .. "energies; what a file lacks is listed as missing. Exit status: 0, 1 a file could\n"
      .. "not be read, 2 bad command line.")
    return
  elseif a:sub(1, 1) == "-" then
    io.stderr:write("rodlab: info: unknown option '", a, "'\n", usage, "\n")
    os.exit(2)
  end
  files[#files + 1] = a
end
if #files == 0 then
  io.stderr:write("rodlab: info: needs a file\n", usage, "\n")
  os.exit(2)
end
local status = 0
for i, path in ipairs(files) do
  local ok, L = pcall(summary, path)
  if i > 1 then print("") end
  if ok then
    print(table.concat(L, "\n"))
  else
    -- the message without the position inside this tool
    io.stderr:write("rodlab: info: ", (tostring(L):gsub("^[^\n:]+:%d+: ", "")), "\n")
    status = 1
  end
end
if status ~= 0 then os.exit(status) end
