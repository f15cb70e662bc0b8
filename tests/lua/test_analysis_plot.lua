-- The plot functions (lua/rodlab/plot.lua) on a short run's HDF5 file: each
-- kind writes a PNG (checked by its signature) and an SVG; bad input errors.
local plot = require("rodlab.plot")
local T = require("rodlab.testing").new("test_analysis_plot")

local rod = rodlab.rod { n = 30, ds = 0.1 }
rod:intrinsic { 1, 0, math.pi / 2 }
local sim = rodlab.sim { rods = { rod }, mu = 8.9e-8, eps = 0.5, dt = 1e-7 }
local h5 = "test_analysis_plot.h5"
sim:run { steps = 400, output = h5, every = 100, overwrite = true, record = { "forces" } } -- for plot.flow

local function starts_with(path, magic)
  local f = io.open(path, "rb")
  if not f then return false end
  local head = f:read(#magic)
  f:close()
  return head == magic
end

for kind, fn in pairs(plot.kinds) do
  local png, svg = "test_plot_" .. kind .. ".png", "test_plot_" .. kind .. ".svg"
  os.remove(png)
  os.remove(svg)
  local ok, err = pcall(fn, h5, png, kind == "nodes" and { nodes = { 1, 30 }, axis = "z" } or nil)
  T.check(ok, kind .. " png: " .. tostring(err))
  T.check(starts_with(png, "\137PNG"), kind .. " wrote a PNG")
  ok, err = pcall(fn, h5, svg)
  T.check(ok, kind .. " svg: " .. tostring(err))
  T.check(starts_with(svg, "<?xml"), kind .. " wrote an SVG")
end
T.check(not pcall(plot.energy, h5, "out.gif"), "an unknown output type is an error")
T.check(not pcall(plot.nodes, h5, "x.png", { axis = "w" }), "an unknown axis is an error")

-- options are checked against the file, and the errors name the caller's line
local ok, err = pcall(function() local out = plot.nodes(h5, "x.png", { nodes = { 1, 31 } }); return out end)
T.check(not ok and err:find("test_analysis_plot.lua:%d+: plot.nodes: nodes = 1,31: node 31 is not in rod 1 %(nodes 1%-30%)"),
  "a node beyond the rod: " .. tostring(err))
T.check(select(2, plot.check(h5, "nodes", { rod = 2 })) == "plot.nodes: rod = 2: " .. h5 .. " has 1 rod",
  "plot.check: a rod the file lacks")
T.check(plot.check(h5, "shape", { stride = 3, scale = 1e-5, time = 1e-5 }) == true, "plot.check: good options")
T.check(select(2, plot.check(h5, "energy", { nodes = { 1 } })):find("unknown option 'nodes'", 1, true),
  "plot.check: an option of another kind")
T.check(select(2, plot.check({ h5, h5 }, "compare", { labels = { "a" } })):find("1 label(s) for 2 file(s)", 1, true),
  "plot.check: labels for each file")

-- a handle given to a plot stays the caller's: open after the plot
local f <close> = rodlab.open(h5)
T.check(pcall(plot.energy, f, "test_plot_handle.png") and f:records() == 5, "a handle stays open after a plot")

-- the energy axis carries the file's unit, exponents raised (SVG text spans)
local function slurp(path)
  local fh <close> = assert(io.open(path, "rb"))
  return fh:read("a")
end
T.check(plot.unit("dag um^2 s^-2") == "dag µm^{2} s^{-2}", "plot.unit: " .. plot.unit("dag um^2 s^-2"))
T.check(slurp("test_plot_energy.svg"):find("energy E (10 fJ)", 1, true) ~= nil, "energy axis in 10 fJ")
local pn_rod = rodlab.rod { n = 10, ds = 0.1 }
pn_rod:moduli { a1 = 35, a2 = 35, a3 = 35, b1 = 8000, b2 = 8000, b3 = 8000 }
pn_rod:intrinsic { 1, 0, math.pi / 2 }
local pn = rodlab.sim { rods = { pn_rod }, mu = 8.9e-4, eps = 0.5, dt = 1e-7, units = "pN-um-s" }
pn:run { steps = 20, output = "test_analysis_plot_pn.h5", every = 10, overwrite = true }
plot.energy("test_analysis_plot_pn.h5", "test_plot_pn.svg")
T.check(slurp("test_plot_pn.svg"):find("energy E (pN µm)", 1, true) ~= nil, "a pN-um-s file's energy axis in pN µm")
ok, err = pcall(plot.compare, { h5, "test_analysis_plot_pn.h5" }, "mixed.png")
T.check(not ok and err:find("different unit systems", 1, true), "compare refuses files of two systems: " .. tostring(err))

-- gnuplot strings: quotes doubled, control characters (a newline would end
-- the command) as spaces
T.check(plot.quote("it's\nsystem('x')") == "'it''s system(''x'')'", "plot.quote: " .. plot.quote("it's\nsystem('x')"))
T.report()
