-- rodlab.open and the file methods on a run written by sim:run: the last
-- record against the in-memory state, the attributes, listing, errors,
-- closing. (Source marker read back from the file: H5_SOURCE_MARKER.)
local T = require("rodlab.testing").new("test_h5")

local path = "lua_test_h5.h5"
local rod = rodlab.rod{ n = 10, ds = 0.1 }
rod:tether{ node = 1, stiffness = 0.5 }
local sim = rodlab.sim{ rods = { rod }, mu = 8.9e-8, eps = 0.5, dt = 1e-7 }
local every, steps = 5, 20
sim:run{ steps = steps, output = path, every = every, overwrite = true }

local function same_nested(a, b)
  if type(a) ~= "table" or type(b) ~= "table" then return a == b end
  if #a ~= #b then return false end
  for i = 1, #a do
    if not same_nested(a[i], b[i]) then return false end
  end
  return true
end

local function has(list, name)
  for _, v in ipairs(list) do
    if v == name then return true end
  end
  return false
end

local f = rodlab.open(path)
local nrec = steps // every + 1
T.check(f:records() == nrec, "records() = " .. f:records() .. ", expected " .. nrec)
T.check(tostring(f):find(path, 1, true) and tostring(f):find(nrec .. " records", 1, true),
  "tostring: " .. tostring(f))
T.check(f:path() == path, "path() = " .. f:path())

do -- series: one entry per output step, the last one the current state
  local time, tdims = f:read("/time")
  local step = f:read("/step")
  T.check(#time == nrec and tdims[1] == nrec and #tdims == 1, "/time has " .. #time .. " entries")
  for i = 1, nrec do
    T.check(step[i] == (i - 1) * every, "step[" .. i .. "] = " .. tostring(step[i]))
  end
  T.check(math.type(step[1]) == "integer", "steps read back as integers")
  T.check(time[nrec] == sim.t, "last time " .. time[nrec] .. " vs sim.t " .. sim.t)
  T.check(step[nrec] == sim.steps, "last step vs sim.steps")

  local x, xdims = f:read("/rod1/positions")
  T.check(same_nested(xdims, { nrec, 10, 3 }), "positions dims " .. table.concat(xdims, "x"))
  T.check(same_nested(x[nrec], rod:positions()), "last positions equal rod:positions()")
  T.check(not same_nested(x[1], x[nrec]), "the rod moved between the first and last record")
  local d, ddims = f:read("/rod1/frames")
  T.check(same_nested(ddims, { nrec, 10, 3, 3 }), "frames dims " .. table.concat(ddims, "x"))
  T.check(same_nested(d[nrec], rod:frames()), "last frames equal rod:frames()")
  local u = f:read("/rod1/velocities")
  T.check(same_nested(u[nrec], sim:velocities()), "last velocities equal sim:velocities()")

  local total, per = sim:energy()
  for _, c in ipairs{ "bend", "twist", "shear", "stretch", "tether", "total" } do
    local e = f:read("/energy/" .. c)
    local e1 = f:read("/rod1/energy/" .. c)
    T.check(#e == nrec and e[nrec] == total[c], "/energy/" .. c .. " last = " .. tostring(e[nrec]))
    T.check(e1[nrec] == per[1][c], "/rod1/energy/" .. c)
  end
end

do -- attributes
  local a = f:attrs("/")
  T.check(a.mu == sim.mu and a.eps == sim.eps and a.dt == sim.dt, "mu, eps, dt")
  T.check(a.nrods == 1 and math.type(a.nrods) == "integer", "nrods = " .. tostring(a.nrods))
  T.check(type(a.rodlab_version) == "string" and #a.rodlab_version > 0, "rodlab_version")
  T.check(type(a.git_rev) == "string" and #a.git_rev > 0, "git_rev")
  T.check(a.created:match("^%d%d%d%d%-%d%d%-%d%dT%d%d:%d%d:%d%dZ$"), "created = " .. a.created)
  T.check(a.final_step == sim.steps, "final_step = " .. tostring(a.final_step))
  T.check(a.records == nrec, "records attribute")
  T.check(type(a.stop_reason) == "string" and a.stop_reason ~= "running",
    "stop_reason = " .. tostring(a.stop_reason))
  T.check(a.scenario_path:find("test_h5.lua", 1, true), "scenario_path = " .. a.scenario_path)
  T.check(a.scenario_source:find("H5_SOURCE_MARKER", 1, true), "scenario_source is this file")
  local r = f:attrs("/rod1")
  T.check(r.n == 10 and r.ds == 0.1, "rod n, ds")
  local m = rod:moduli()
  T.check(r.a1 == m.a1 and r.a3 == m.a3 and r.b1 == m.b1 and r.b3 == m.b3, "moduli")
  T.check(r.omega_kind == "const" and same_nested(r.omega, { 0, 0, 0 }), "omega const 0")
  T.check(r.ntethers == 1 and r.tether_node == 1 and r.tether_stiffness == 0.5, "tether")
  T.check(#r.tether_anchor == 3, "tether anchor is 3 numbers")
  T.check(f:attrs("/rod1/positions").units == "um", "positions in um")
  T.check(f:attrs("/time").units == "s", "time in s")
  T.check(f:attrs("/energy/total").units == "dag um^2 s^-2" and f:attrs("/").units == "thesis", "energy in the thesis' unit (10 fJ)")
end

do -- listing
  local names, kinds = f:list("/")
  for _, name in ipairs{ "energy", "params", "rod1", "step", "time" } do
    T.check(has(names, name), "/ lists " .. name)
  end
  T.check(kinds.rod1 == "group" and kinds.time == "dataset", "kinds of rod1 and time")
  T.check(has(f:list("/rod1"), "positions"), "/rod1 lists positions")
  T.check(select(2, f:list()).energy == "group", "list() defaults to /")
end

do -- errors name the file and the object
  local ok, msg = pcall(f.read, f, "/rod9/positions")
  T.check(not ok and msg:find("/rod9/positions", 1, true) and msg:find(path, 1, true),
    "missing dataset: " .. tostring(msg))
  ok, msg = pcall(f.read, f, "/rod1")
  T.check(not ok and msg:find("not a dataset", 1, true), "a group is not a dataset: " .. tostring(msg))
  ok, msg = pcall(f.attrs, f, "/nowhere")
  T.check(not ok and msg:find("/nowhere", 1, true), "attrs of a missing object: " .. tostring(msg))
  ok, msg = pcall(f.list, f, "/time")
  T.check(not ok and msg:find("not a group", 1, true), "list of a dataset: " .. tostring(msg))
  ok, msg = pcall(rodlab.open, "no_such_file.h5")
  T.check(not ok and msg:find("no_such_file.h5", 1, true), "open missing file: " .. tostring(msg))
  ok, msg = pcall(sim.run, sim, { steps = 1, output = path, every = 1 })
  T.check(not ok and msg:find(path, 1, true) and msg:find("overwrite = true", 1, true),
    "refuses to overwrite: " .. tostring(msg))
end

do -- per-segment energies sum to the rod's elastic energy in every record
  local seg, tot, tether = f:read("/rod1/segment_energy"), f:read("/rod1/energy/total"),
    f:read("/rod1/energy/tether")
  local worst = 0
  for r = 1, #tot do
    tot[r] = tot[r] - tether[r]
    local sum = 0
    for _, e in ipairs(seg[r]) do sum = sum + e[1] + e[2] + e[3] + e[4] end
    worst = math.max(worst, math.abs(sum - tot[r]) / tot[r])
  end
  T.check(#seg == #tot and worst < 1e-12, "segment energies add up: worst relative error " .. worst)
end

f:close()
f:close()
T.check(tostring(f) == "rodlab.h5file: closed", "tostring after close: " .. tostring(f))
local ok, msg = pcall(f.read, f, "/time")
T.check(not ok and msg:find("closed", 1, true), "read after close: " .. tostring(msg))

do -- <close> closes at the end of the scope
  local kept
  do
    local g <close> = rodlab.open(path)
    kept = g
    T.check(g:records() == nrec, "records through <close> variable")
  end
  T.check(tostring(kept) == "rodlab.h5file: closed", "closed by <close>")
end

-- string datasets: a results table's columns read back as lists of strings
do
  rodlab.write_table("lua_test_h5_table.h5", {
    { name = "status", values = { "done", "", "failed" } }, { name = "steps", values = { 1, 2, 3 } } })
  local t <close> = rodlab.open("lua_test_h5_table.h5")
  local s, dims = t:read("/status")
  T.check(#s == 3 and s[1] == "done" and s[2] == "" and s[3] == "failed" and dims[1] == 3 and #dims == 1,
    "a string column reads as a list of strings")
  T.check(t:read("/steps")[3] == 3, "the number column beside it")
end

T.report()
