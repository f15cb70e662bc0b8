-- The plot functions (lua/rodlab/plot.lua) on a short run's HDF5 file: each
-- kind writes a PNG (checked by its signature) and an SVG; bad input errors.
local plot = require("rodlab.plot")
local T = require("rodlab.testing").new("test_analysis_plot")

local rod = rodlab.rod { n = 30, ds = 0.1 }
rod:intrinsic { 1, 0, math.pi / 2 }
local sim = rodlab.sim { rods = { rod }, mu = 8.9e-8, eps = 0.5, dt = 1e-7 }
local h5 = "test_analysis_plot.h5"
sim:run { steps = 400, output = h5, every = 100, overwrite = true }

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
T.check(not pcall(plot.energy, h5, "out.pdf"), "an unknown output type is an error")
T.check(not pcall(plot.nodes, h5, "x.png", { axis = "w" }), "an unknown axis is an error")
T.report()
