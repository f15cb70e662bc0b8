-- rodlab.repl: help comes from the docs and covers the whole API (so the two
-- cannot drift apart), results print readably, Tab completes fields and
-- methods.
local t = require("rodlab.testing").new("test_repl")
local check = t.check
local repl = require("rodlab.repl")

local d, why = repl.docs()
check(d ~= nil, "the docs are read: " .. tostring(why))
d = d or { topics = {}, fields = {} }

-- every function of the module and every method of its objects has a
-- section in docs/lua-api.md or docs/output.md
local rod = rodlab.rod{ n = 5, ds = 0.1 }
local sim = rodlab.sim{ rods = { rod }, mu = 8.9e-8, eps = 0.5, dt = 1e-7 }
local wave = rodlab.wave.helical{ kappa = 0.1, tau = 0.3, sigma = 2e4 }
os.remove("test_repl.h5"); os.remove("test_repl.xdmf")
sim:run{ steps = 1, output = "test_repl.h5", progress = false }
local file <close> = rodlab.open("test_repl.h5")
local api = {}
local function module(tbl, prefix)
  for k, v in pairs(tbl) do
    if type(v) == "function" then api[#api + 1] = prefix .. k
    elseif type(v) == "table" then module(v, prefix .. k .. ".") end
  end
end
module(rodlab, "rodlab.")
for short, obj in pairs{ rod = rod, sim = sim, wave = wave, file = file } do
  local methods = getmetatable(obj).__index
  if type(methods) == "function" then _, methods = debug.getupvalue(methods, 1) end
  for k, v in pairs(methods) do
    if type(v) == "function" then api[#api + 1] = short .. ":" .. k end
  end
end
table.sort(api)
check(#api > 30, #api .. " functions and methods")
for _, name in ipairs(api) do check(d.topics[name], "no section documents " .. name) end

-- every documented field exists (the integrator's own on a sim of each method)
local bdf = rodlab.sim{ rods = { rodlab.rod{ n = 5, ds = 0.1 } }, mu = 8.9e-8, eps = 0.5, method = "bdf" }
for short, obj in pairs{ rod = rod, sim = sim } do
  check(d.fields[short] and #d.fields[short] >= 3, short .. " has documented fields")
  for _, f in ipairs(d.fields[short] or {}) do
    check(obj[f] ~= nil or (short == "sim" and bdf[f] ~= nil),
          ("the documented field %s.%s exists"):format(short, f))
  end
end

-- help prints the documented signature
local h = repl.help_text(rodlab.sim)
check(h:find("rodlab.sim{ rods = { rod, ... }, mu = MU, eps = EPS, dt = DT", 1, true),
      "help(rodlab.sim) has the signature: " .. h)
check(h:find("Rods in one unbounded Stokes flow", 1, true), "help(rodlab.sim) has the first paragraph: " .. h)
check(not h:find("\n%[, contact"), "help(rodlab.sim): the signature's continuation lines stay in the signature")
check(repl.help_text(sim.run):find("sim:run{ t_end = T | steps = N", 1, true), "help(sim.run)")
local wh = repl.help_text(require("rodlab.whirling").run)
check(wh:find("whirling.run(P)", 1, true) and wh:find("The whirling library", 1, true),
      "help(whirling.run) finds its row in docs/lua-api.md: " .. wh)
local pe = repl.help_text(require("rodlab.plot").energy)
check(pe:find("plot.energy(file, out", 1, true) and pe:find("docs/analysis.md", 1, true),
      "help(plot.energy) finds its paragraph in docs/analysis.md: " .. pe)
check(repl.help_text(rod.moduli):find("(docs/lua-api.md", 1, true), "help names its file")
check(repl.help_text("file:read"):find("file:read(dataset) -> values, dims", 1, true),
      "help of a name from output.md")
check(repl.help_text(rod):find("rod:positions() -> { {x, y, z}, ... }", 1, true)
      and repl.help_text(rod):find("rod.length", 1, true), "help(rod) lists methods and fields")
check(repl.help_text():find("sim:step", 1, true), "help() lists the topics")
check(tostring(repl.help) == repl.help_text(), "`help` printed is the overview")
check(repl.help_text("nosuch"):find("no topic 'nosuch'", 1, true), "an unknown topic")
check(repl.help_text(print):find("not part of the documented API", 1, true), "help(print)")

-- results
check(repl.format({ total = 1.5, bend = 0.25 }) == "{ bend = 0.25, total = 1.5 }", "sorted keys")
check(repl.format({ 1, 2, { a = "x" } }) == '{ 1, 2, { a = "x" } }', "a sequence, nested")
check(repl.format({}) == "{}", "empty")
local cyc = {}
cyc.self = cyc
check(repl.format(cyc):find("<cycle", 1, true), "a cycle")
local long = {}
for i = 1, 100 do long[i] = i end
local cut = repl.format(long)
check(cut:find("\n  40,\n", 1, true) and not cut:find("\n  41,", 1, true), "a long table shows repl.max_items entries")
check(cut:find("... 60 more (100 entries", 1, true), "... and says how many it left out: " .. cut:sub(-60))
local mid = {}
for i = 1, 20 do mid["k" .. i] = i end
check(not repl.format(mid):find("more", 1, true), "20 entries are all shown (more than 12)")
check(repl.format(rod:moduli()):find("a1 = 0.0035", 1, true), "rod:moduli()")
check(repl.format(sim:energy()):find("^{\n  bend = "), "sim:energy() over several lines")
check(repl.format("text") == "text" and repl.format(rod) == tostring(rod), "strings and objects")

-- completion, without running code
_G.test_sim, _G.test_rod = sim, rod
local function has(list, x) for _, v in ipairs(list) do if v == x then return true end end end
check(has(repl.complete("test_sim.t"), "test_sim.t"), "sim.t completes")
check(has(repl.complete("test_sim.st"), "test_sim.steps") and has(repl.complete("test_sim.st"), "test_sim.step"),
      "sim.st: field and method")
check(not has(repl.complete("test_sim:st"), "test_sim:steps"), "sim:st: methods only")
check(has(repl.complete("test_rod.le"), "test_rod.length"), "rod.length completes")
check(has(repl.complete("rodlab.wave.he"), "rodlab.wave.helical"), "nested tables")
check(has(repl.complete("string.for"), "string.format"), "a table of the standard library")
check(#repl.complete("nosuch.x") == 0, "nothing after an unknown name")
_G.test_num, _G.test_str = 5, "text"
check(#repl.complete("test_num:") == 0 and #repl.complete("test_num.") == 0, "a number has no methods")
check(#repl.complete("(5):") == 0 and #repl.complete(":") == 0 and #repl.complete(":up") == 0,
      "':' after no name offers nothing (not the globals)")
check(has(repl.complete("test_str:up"), "test_str:upper"), "a string's methods after ':'")
local ran = false
_G.test_trap = setmetatable({}, { __index = function() ran = true end })
repl.complete("test_trap.x.y")
check(not ran, "completion runs no __index function")

t.report()
