-- Time per step of many filaments (as scenarios/many_rods.lua: straight,
-- Omega = (1, 0, pi/2), 1.5 um apart) on the ranks this runs on and
-- threads= threads each: the median of reps= timings of steps= steps,
-- after warm= steps. Rank 0 prints one line: nodes, ranks, threads, wall
-- ms per step (the slowest rank's), CPU ms per step summed over ranks.
--   mpirun -n 2 rodlab run bench/scaling.lua rods=64 n=100 threads=1
-- tools/scaling.sh runs the whole matrix of docs/SCALING.md.
local R, n = rodlab.arg("rods", 64), rodlab.arg("n", 100)
local threads, steps = rodlab.arg("threads", 1), rodlab.arg("steps", 20)
local reps, warm = rodlab.arg("reps", 3), rodlab.arg("warm", 2)
local side, I = math.ceil(math.sqrt(R)), { { 1, 0, 0 }, { 0, 1, 0 }, { 0, 0, 1 } }
local rods = {}
for r = 0, R - 1 do
  local pts, frames = {}, {}
  for k = 1, n do pts[k], frames[k] = { 1.5 * (r % side), 1.5 * (r // side), 0.1 * (k - 1) }, I end
  local rod = rodlab.rod { ds = 0.1, points = pts, frames = frames }
  rod:intrinsic { 1, 0, math.pi / 2 }
  rods[#rods + 1] = rod
end
local sim = rodlab.sim { rods = rods, mu = 8.9e-8, eps = 0.5, dt = 1e-7, threads = threads }
sim:step(warm)
local walls, cpus = {}, {}
for i = 1, reps do
  local w0, c0 = rodlab.clock(), os.clock()
  sim:step(steps)
  walls[i], cpus[i] = (rodlab.clock() - w0) / steps, (os.clock() - c0) / steps
end
table.sort(walls)
table.sort(cpus)
local mine = string.format("%.17g %.17g", walls[(reps + 1) // 2], cpus[(reps + 1) // 2])
local all = rodlab.mpi.gather(mine)
if all then
  local wall, cpu = 0, 0
  for _, s in ipairs(all) do
    local w, c = s:match("(%S+) (%S+)")
    wall, cpu = math.max(wall, tonumber(w)), cpu + tonumber(c)
  end
  print(string.format("nodes %6d  ranks %d  threads %d  wall %9.3f ms/step  cpu %9.3f ms/step",
    R * n, sim.ranks, threads, 1e3 * wall, 1e3 * cpu))
end
