-- Many interacting rods: a square grid of free straight filaments, side by
-- side along z, each with the intrinsic curvature and twist of thesis
-- Section 4.1, Omega = (1, 0, pi/2) um^-1, relaxing towards its helix in
-- one Stokes flow, every filament stirred by all the others. 64 filaments
-- of 100 nodes (6400 nodes) by default.
-- Parameters (Tables 4.1, 4.2 for each filament): ds = 0.1 um, dt = 1e-7 s,
-- eps = 0.5 um, a = 3.5e-3, b = 0.8, mu = 8.9e-8 dag um^-1 s^-1 (as
-- scenarios/default.lua); spacing between neighbouring axes 1.5 um (three
-- blob radii). The sums are O(N^2): under mpirun every rank takes a share
-- of them (docs/SCALING.md), with results bit-identical to one process.
--   rodlab run scenarios/many_rods.lua steps=200
--   mpirun -n 2 rodlab run scenarios/many_rods.lua threads=1 figure=many.png
-- Prints the energy before and after and a digest of the final state (hex
-- floats: runs with any number of ranks or threads print the same).
local P = {
  rods = rodlab.arg("rods", 64),          -- filaments, on a square grid
  n = rodlab.arg("n", 100),               -- nodes each
  spacing = rodlab.arg("spacing", 1.5),   -- um between neighbouring axes
  steps = rodlab.arg("steps", 2000),
  every = rodlab.arg("every", 100),       -- steps between output records
  threads = rodlab.arg("threads", 1),     -- per rank
  out = rodlab.arg("out", "many_rods.h5"), -- "" for none
  figure = rodlab.arg("figure", ""),      -- .png or .svg of the final shapes
}
local ds, side = 0.1, math.ceil(math.sqrt(P.rods))
local I = { { 1, 0, 0 }, { 0, 1, 0 }, { 0, 0, 1 } }
local rods = {}
for r = 0, P.rods - 1 do
  local x, y = P.spacing * (r % side), P.spacing * (r // side)
  local pts, frames = {}, {}
  for k = 1, P.n do
    pts[k], frames[k] = { x, y, ds * (k - 1) }, I
  end
  local rod = rodlab.rod { ds = ds, points = pts, frames = frames }
  rod:intrinsic { 1, 0, math.pi / 2 }
  rods[#rods + 1] = rod
end
local sim = rodlab.sim { rods = rods, mu = 8.9e-8, eps = 0.5, dt = 1e-7, threads = P.threads }
local lead = rodlab.mpi.rank() == 0
local function say(...) if lead then print(string.format(...)) end end

local e0 = sim:energy().total
say("%d filaments x %d nodes = %d nodes, sums over %d rank(s) x %d thread(s)", P.rods, P.n,
  P.rods * P.n, sim.ranks, P.threads)
local opts = { steps = P.steps }
if P.out ~= "" then opts.output, opts.every, opts.overwrite = P.out, P.every, true end
local why, res = sim:run(opts)
local e = sim:energy()
say("%s after %d steps (t = %.6g s) in %.2f s: %.3f s per step", why, sim.steps, sim.t,
  res.wall, res.wall / math.max(1, res.steps))
say("energy %.6g -> %.6g (bend %.4g, twist %.4g)", e0, e.total, e.bend, e.twist)

-- Digest: the sums of every coordinate and frame entry, in rod and node order.
local sx, sd = 0.0, 0.0
for _, rod in ipairs(rods) do
  for _, p in ipairs(rod:positions()) do sx = sx + p[1] + p[2] + p[3] end
  for _, f in ipairs(rod:frames()) do
    for a = 1, 3 do sd = sd + f[a][1] + f[a][2] + f[a][3] end
  end
end
say("digest %a %a %a", sx, sd, e.total)

-- The final shapes in 3D, one colour per filament.
if lead and P.figure ~= "" then
  local term = P.figure:match("%.svg$") and "svg size 900,700 dynamic font 'sans,12'"
    or "pngcairo size 1000,800 font 'sans,12'"
  local path = os.tmpname()
  local f = assert(io.open(path, "w"))
  f:write("$S << EOD\n")
  for r, rod in ipairs(rods) do
    for _, p in ipairs(rod:positions()) do f:write(string.format("%.7g %.7g %.7g %d\n", p[1], p[2], p[3], r)) end
    f:write("\n\n")
  end
  f:write("EOD\n")
  f:write("set encoding utf8\nset terminal ", term, "\n")
  f:write(string.format("set output '%s'\n", P.figure:gsub("'", "''")))
  f:write("set xlabel 'x (µm)'\nset ylabel 'y (µm)'\nset zlabel 'z (µm)' rotate\n",
    "set view 62, 35\nset ticslevel 0\nset view equal xyz\nunset colorbox\nset palette rgb 33,13,10\n",
    string.format("set title '%d filaments of %d nodes, t = %.4g s (%d steps), E = %.4g → %.4g'\n",
      P.rods, P.n, sim.t, sim.steps, e0, e.total),
    "splot $S using 1:2:3:4 with lines lw 2 lc palette notitle\nunset output\n")
  f:close()
  local ok = os.execute("gnuplot '" .. path .. "' 2>&1")
  os.remove(path)
  if not ok then error("many_rods: gnuplot failed for " .. P.figure) end
  say("wrote %s", P.figure)
end
if P.out ~= "" then say("wrote %s", P.out) end
