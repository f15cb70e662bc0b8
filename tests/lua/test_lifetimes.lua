-- Objects closed, collected or __gc-called during their own calls, and the
-- state that runs a rod's Omega function: each case once read freed memory
-- (seen by the ASan build, and by tools/valgrind.sh for what happens inside
-- liblua); here each must end with a defined result.
local t = require("rodlab.testing").new("test_lifetimes")
local check, err = t.check, t.fails


local function new_sim(rods)
  return rodlab.sim{ rods = rods, mu = 8.9e-8, eps = 0.5, dt = 1e-7 }
end

-- a rod closed inside its own Omega, outside any sim: the evaluation ends first
for _, method in ipairs{ "energy", "segment_energy", "omega" } do
  local r = rodlab.rod{ n = 10, ds = 0.1 }
  local calls = 0
  r:intrinsic(function(s, time)
    calls = calls + 1
    r:close()
    collectgarbage()
    return 0, 0, 0
  end)
  local ok, res = pcall(r[method], r, 0.05)
  check(ok and res ~= nil, method .. " of a rod that its Omega closes returns: " .. tostring(res))
  check(tostring(r) == "rodlab.rod (closed)", method .. ": the close happened once it returned")
  err(function() r:positions() end, "closed rod")
end
do
  local r = rodlab.rod{ n = 10, ds = 0.1 }
  r:intrinsic(function() getmetatable(r).__gc(r); return 0, 0, 0 end)
  check(pcall(r.energy, r), "__gc called by hand inside the rod's own Omega waits too")
  check(tostring(r) == "rodlab.rod (closed)", "... and then closes it")
end

-- a rod closed inside its own Omega while a sim steps it: freed with the sim
do
  local r = rodlab.rod{ n = 10, ds = 0.1 }
  r:intrinsic(function() r:close(); collectgarbage(); return 0, 0, 0 end)
  local s = new_sim{ r }
  s:step(3)
  check(s.steps == 3, "the sim steps on a rod whose close waits")
  s:close()
  check(tostring(r) == "rodlab.rod (closed)", "the rod closes with the sim")
end

-- a sim closed inside its own stop or Omega function: closed when it returns
do
  local s = new_sim{ rodlab.rod{ n = 10, ds = 0.1 } }
  s:run{ steps = 3, stop = function(x) x:close(); collectgarbage(); return false end }
  check(tostring(s) == "rodlab.sim (closed)", "closed in its stop function")
  local r = rodlab.rod{ n = 10, ds = 0.1 }
  local s2
  r:intrinsic(function() if s2 then s2:close() end; collectgarbage(); return 0, 0, 0 end)
  s2 = new_sim{ r }
  s2:step(2)
  check(tostring(s2) == "rodlab.sim (closed)", "closed in an Omega function")
  getmetatable(s2).__gc(s2)
  err(function() s2:step(1) end, "closed sim")
  for _, query in ipairs{ "velocities", "angular_velocities", "energy" } do
    local r3 = rodlab.rod{ n = 10, ds = 0.1 }
    local s3
    r3:intrinsic(function() if s3 then s3:close() end; return 0, 0, 0 end)
    s3 = new_sim{ r3 }
    local res = s3[query](s3)
    check(type(res) == "table" and next(res) ~= nil and tostring(s3) == "rodlab.sim (closed)",
          "sim:" .. query .. " whose Omega closes the sim returns what it computed")
  end
end

-- the state that evaluates a rod is the one of the call: a coroutine that
-- stepped a shared rod, or evaluated it, and was collected, is not used after
do
  local r = rodlab.rod{ n = 10, ds = 0.1 }
  local evaluated_in = {}
  r:intrinsic(function()
    evaluated_in[coroutine.running()] = true
    return 0, 0, 0
  end)
  local a, b = new_sim{ r }, new_sim{ r }
  local stops = 0
  a:run{ steps = 4, stop = function()
    stops = stops + 1
    coroutine.wrap(function() b:step(1) end)()
    collectgarbage(); collectgarbage()
    return false
  end }
  check(a.steps == 4 and b.steps == stops and stops > 0,
        "a coroutine stepping a shared rod inside a stop function")
  local r2 = rodlab.rod{ n = 10, ds = 0.1 }
  r2:intrinsic(function(s)
    if s < 0.1 then coroutine.wrap(function() r2:omega(0.5) end)() end
    return 0, 0, 0
  end)
  local c = new_sim{ r2 }
  c:run{ steps = 4, stop = function() collectgarbage(); collectgarbage(); return false end }
  check(c.steps == 4, "a coroutine evaluating the rod inside its own Omega")
  local r3 = rodlab.rod{ n = 10, ds = 0.1 }
  local where
  r3:intrinsic(function() where = coroutine.running(); return 0, 0, 0 end)
  coroutine.wrap(function() r3:energy() end)()
  collectgarbage(); collectgarbage()
  local main = coroutine.running()
  new_sim{ r3 }:step(1)
  check(where == main, "after a coroutine evaluated it, a sim evaluates the rod in its own state")
end

-- option tables are data: no metamethod runs, so none can close the object
do
  local r = rodlab.rod{ n = 10, ds = 0.1 }
  local s = new_sim{ r }
  local closing = { __index = function() s:close(); r:close(); collectgarbage() end,
                    __len = function() r:close(); return 3 end }
  check(s:run(setmetatable({ steps = 2 }, closing)) == "steps", "sim:run with a closing __index")
  r:tether(setmetatable({ node = 1, stiffness = 1 }, closing))
  r:moduli(setmetatable({ a1 = 1e-3 }, closing))
  err(function() r:intrinsic(setmetatable({}, closing)) end, "must hold 3 numbers, got 0")
  check(s.steps == 2 and r.n == 10 and #r:tethers() == 1 and r:moduli().a1 == 1e-3,
        "nothing was closed")
end

-- NUL bytes in the keys of option tables
err(function() rodlab.rod{ ["n\0x"] = 5, n = 10, ds = 0.1 } end, "key 'n\\0x' holds a NUL byte")
do
  local s = new_sim{ rodlab.rod{ n = 5, ds = 0.1 } }
  err(function() s:run{ ["output\0.h5"] = "x.h5", steps = 1 } end, "key 'output\\0.h5' holds a NUL byte")
  check(s.steps == 0, "a run with a NUL key does not start")
end

-- file names: empty, with a NUL byte
do
  local s = new_sim{ rodlab.rod{ n = 5, ds = 0.1 } }
  os.remove("test_lifetimes.h5"); os.remove("test_lifetimes.xdmf")
  s:run{ steps = 1, output = "test_lifetimes.h5", progress = false }
  local f <close> = rodlab.open("test_lifetimes.h5")
  err(function() f:read("") end, "no dataset ''")
  err(function() f:attrs("") end, "no object ''")
  err(function() f:list("") end, "no group ''")
  err(function() f:read("/time\0/rod1") end, "holds a NUL byte")
  err(function() rodlab.open("test_lifetimes.h5\0.txt") end, "holds a NUL byte")
end

t.report()
