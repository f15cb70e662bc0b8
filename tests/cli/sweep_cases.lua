-- The sweep of tests/cli/test_sweep.sh: a short relaxation of a small free
-- rod per case over the bending modulus and dt; dt = 2e-6 blows up (a
-- failed case), and a = 9 raises a Lua error. out=NAME names the sweep;
-- steps=N (default 50) is a parameter the sweep does not vary.
local steps = rodlab.arg("steps", 50)
local t = rodlab.sweep {
  output = rodlab.arg("out", "sw"),
  params = { a = { 1.5e-3, 3.5e-3, 9 }, dt = { 1e-7, 2e-6 } },
  run = function(p, out)
    if p.a == 9 then error("a = 9 is refused") end
    local rod = rodlab.rod { n = 20, ds = 0.1 }
    rod:moduli { a1 = p.a, a2 = p.a }
    rod:intrinsic { 1, 0, math.pi / 2 }
    local sim = rodlab.sim { rods = { rod }, mu = 8.9e-8, eps = 0.5, dt = p.dt }
    sim:run { steps = steps, output = out, every = 25 }
    local e = sim:energy()
    return { energy = e.total, bend = e.bend, z_end = rod:positions()[20][3], ranks = sim.ranks,
             steps = sim.steps, note = "n=" .. rod.n }
  end,
}
if t then
  print(string.format("table %s: %d done, %d skipped, %d failed", t.path, t.counts.done,
    t.counts.skipped, t.counts.failed))
end
