-- What the thesis reads off its runs (docs/analysis.md). Functions of plain
-- tables: positions {{x,y,z}, ...}, frames {{{d1},{d2},{d3}}, ...}, time
-- series as arrays, so every function works on a live sim and on data read
-- back from an HDF5 file.
local rodlab = require("rodlab")

local analysis = {}

local function dot(a, b) return a[1] * b[1] + a[2] * b[2] + a[3] * b[3] end
local function sub(a, b) return { a[1] - b[1], a[2] - b[2], a[3] - b[3] } end
local function norm(a) return math.sqrt(dot(a, a)) end

local function check_series(fn, t, v)
  if type(t) ~= "table" or type(v) ~= "table" or #t ~= #v or #t < 2 then
    error(string.format("analysis.%s: need two series of equal length >= 2 (got %s and %s)",
      fn, type(t) == "table" and #t or type(t), type(v) == "table" and #v or type(v)), 3)
  end
end

-- Linear interpolation of a series (numbers or {x,y,z}) at time s.
local function interp(t, v, s)
  local lo, hi = 1, #t
  if s <= t[lo] then return v[lo] end
  if s >= t[hi] then return v[hi] end
  while hi - lo > 1 do
    local mid = (lo + hi) // 2
    if t[mid] <= s then lo = mid else hi = mid end
  end
  local w = (s - t[lo]) / (t[hi] - t[lo])
  if type(v[lo]) == "number" then return v[lo] + w * (v[hi] - v[lo]) end
  local a, b = v[lo], v[hi]
  return { a[1] + w * (b[1] - a[1]), a[2] + w * (b[2] - a[2]), a[3] + w * (b[3] - a[3]) }
end
analysis.interp = interp

-- The window of whole periods used for speeds and amplitudes: the largest
-- number N >= 1 of periods T that fit between `from` (default t[1]) and the
-- last sample. Returns t0, t1, N.
function analysis.window(t, period, from)
  from = from or t[1]
  local span = t[#t] - from
  local N = math.floor(span / period + 1e-9)
  if N < 1 then
    error(string.format("analysis.window: %.6g s after t = %.6g s holds no whole period of %.6g s",
      span, from, period), 2)
  end
  return from, from + N * period, N
end

-- Mean velocity of a node between t0 and t1: the displacement over the
-- elapsed time (the thesis' swimming speed). X is the node's track, one
-- {x,y,z} per time in t. opts: { t0=, t1= } or { period=, from= } (whole
-- periods, see analysis.window). Returns speed (um/s), velocity {vx,vy,vz},
-- and the window { t0=, t1=, periods= }.
function analysis.speed(t, X, opts)
  check_series("speed", t, X)
  opts = opts or {}
  local t0, t1, N = opts.t0 or t[1], opts.t1 or t[#t], nil
  if opts.period then t0, t1, N = analysis.window(t, opts.period, opts.from) end
  local a, b = interp(t, X, t0), interp(t, X, t1)
  local dt = t1 - t0
  local v = { (b[1] - a[1]) / dt, (b[2] - a[2]) / dt, (b[3] - a[3]) / dt }
  return norm(v), v, { t0 = t0, t1 = t1, periods = N }
end

-- Direction of travel of a velocity (or displacement) vector: the axis
-- carrying most of it, as "+z", "-x", ...
function analysis.direction(v)
  local best, axis = -1, 1
  for i = 1, 3 do
    if math.abs(v[i]) > best then best, axis = math.abs(v[i]), i end
  end
  return (v[axis] < 0 and "-" or "+") .. ({ "x", "y", "z" })[axis]
end

-- Half the peak-to-peak range of a scalar series over [t0, t1] (default the
-- whole series): the amplitude of an oscillation. Returns amplitude, mean.
function analysis.amplitude(t, v, t0, t1)
  check_series("amplitude", t, v)
  t0, t1 = t0 or t[1], t1 or t[#t]
  local lo, hi, sum, n = math.huge, -math.huge, 0, 0
  for i = 1, #t do
    if t[i] >= t0 - 1e-15 and t[i] <= t1 + 1e-15 then
      lo, hi, sum, n = math.min(lo, v[i]), math.max(hi, v[i]), sum + v[i], n + 1
    end
  end
  if n == 0 then error("analysis.amplitude: no samples in the window", 2) end
  return 0.5 * (hi - lo), sum / n
end

-- One component (1 = x, 2 = y, 3 = z) of a track {{x,y,z}, ...}.
function analysis.component(X, i)
  local c = {}
  for k = 1, #X do c[k] = X[k][i] end
  return c
end

-- Track of node k through a series of position snapshots P[record][node].
function analysis.track(P, k)
  local X = {}
  for r = 1, #P do X[r] = P[r][k] end
  return X
end

-- Period of an oscillating scalar series: mean interval between upward
-- crossings of its mean over [t0, t1]. Returns the period and the number of
-- crossings used (nil if fewer than two).
function analysis.period(t, v, t0, t1)
  check_series("period", t, v)
  local _, mean = analysis.amplitude(t, v, t0, t1)
  t0, t1 = t0 or t[1], t1 or t[#t]
  local first, last, count
  for i = 2, #t do
    if t[i - 1] >= t0 and t[i] <= t1 and v[i - 1] < mean and v[i] >= mean then
      local c = t[i - 1] + (mean - v[i - 1]) / (v[i] - v[i - 1]) * (t[i] - t[i - 1])
      first = first or c
      last, count = c, (count or 0) + 1
    end
  end
  if not count or count < 2 then return nil, count or 0 end
  return (last - first) / (count - 1), count
end

-- Component energy of one segment from rod:segment_energy(t): accepts keyed
-- {bend=, twist=, shear=, stretch=} or positional {bend, twist, shear, stretch}.
local order = { bend = 1, twist = 2, shear = 3, stretch = 4 }
local function seg_part(seg, what)
  if what == "total" then
    return seg_part(seg, "bend") + seg_part(seg, "twist") + seg_part(seg, "shear")
      + seg_part(seg, "stretch")
  end
  local v = seg[what] or seg[order[what]]
  if v == nil then error("analysis: unknown energy component '" .. tostring(what) .. "'", 3) end
  return v
end

-- Energy per third of the rod (Fig. 4.2): the n-1 segments split into three
-- runs of floor((n-1)/3) (M = 100: 33 segments each; the remainder goes to
-- the last third). Returns { {total=,bend=,twist=,shear=,stretch=}, x3 }.
function analysis.thirds(segs)
  local m = #segs
  local size = m // 3
  if size < 1 then error("analysis.thirds: need at least 3 segments", 2) end
  local out = {}
  for j = 1, 3 do
    local e = { total = 0, bend = 0, twist = 0, shear = 0, stretch = 0 }
    local last = j == 3 and m or j * size
    for k = (j - 1) * size + 1, last do
      for what in pairs(e) do e[what] = e[what] + seg_part(segs[k], what) end
    end
    out[j] = e
  end
  return out
end

-- Share of one energy component ("bend", "twist", ...) held by the two end
-- segments (Fig. 4.3): (e_1 + e_{n-1}) / sum over all segments; 0 if the
-- component is zero everywhere.
function analysis.end_share(segs, what)
  local sum = 0
  for k = 1, #segs do sum = sum + seg_part(segs[k], what) end
  if sum == 0 then return 0 end
  return (seg_part(segs[1], what) + seg_part(segs[#segs], what)) / sum
end

-- Curvature along the rod from positions (Fig. 4.7, 4.11): the discrete
-- curvature at interior nodes (turning angle over mean segment length).
-- Returns arrays s (arc length from node 1, um) and kappa (1/um), nodes 2..n-1.
function analysis.curvature(pos)
  local kappa = require("rodlab.helix").frenet(pos)
  local s, k, arc = {}, {}, 0
  for i = 2, #pos - 1 do
    arc = arc + norm(sub(pos[i], pos[i - 1]))
    s[#s + 1], k[#k + 1] = arc, kappa[i]
  end
  return s, k
end

-- Strains from frames, per segment k (nodes k, k+1), as the model defines
-- them (docs/model.md, Eq. M4): the C function behind rod:strains(), for
-- frames read back from a file. Returns arrays s (arc length of the half
-- point, (k - 1/2) ds), kappa = sqrt(k1^2 + k2^2), and the strain vectors
-- {k1, k2, k3}.
analysis.strains = rodlab.strains

-- Minimum distance between nodes i < j with j - i >= gap (default 2: all
-- non-neighbouring pairs) of one rod; for self-contact (Fig. 4.12) pass a gap
-- of about the contact's arc length over ds. Returns distance, i, j.
function analysis.min_distance(pos, gap)
  gap = gap or 2
  local best, bi, bj = math.huge, nil, nil
  for i = 1, #pos - gap do
    local p = pos[i]
    for j = i + gap, #pos do
      local q = pos[j]
      local d2 = (p[1] - q[1])^2 + (p[2] - q[2])^2 + (p[3] - q[3])^2
      if d2 < best then best, bi, bj = d2, i, j end
    end
  end
  return math.sqrt(best), bi, bj
end

-- Stopping criterion on a series: the first index i with v[i] <= threshold,
-- or nil. Convention: sim.steps counts completed steps; the thesis prints
-- the index of the step whose pre-update energy passed the test, which is
-- completed + 1 (see analysis.thesis_steps).
function analysis.first_below(v, threshold)
  for i = 1, #v do
    if v[i] <= threshold then return i end
  end
  return nil
end

-- The thesis' step number for a run that stopped after `completed` steps.
function analysis.thesis_steps(completed)
  return completed + 1
end

-- Relative difference (ours - theirs) / |theirs|.
function analysis.reldiff(ours, theirs)
  return (ours - theirs) / math.abs(theirs)
end

-- The unit system of an output file (an open rodlab.open handle), as
-- rodlab.units gives it ({ name, label, si, ... }), by the file's root
-- attribute `units`. A file without it predates the unit systems and is in
-- the thesis' units (its own labels then said fJ, pN: they were wrong);
-- nil for a system this rodlab does not know.
function analysis.units(f)
  return rodlab.units[f:attrs("/").units or "thesis"]
end

-- Number of helical turns of a centreline: the helix axis is the mean of
-- the cross products of consecutive tangent changes; the tangents projected
-- on the plane normal to it turn by 2 pi per turn. Returns turns, axis.
function analysis.turns(pos)
  local t = {}
  for k = 1, #pos - 1 do
    local d = sub(pos[k + 1], pos[k])
    local l = norm(d)
    t[k] = { d[1] / l, d[2] / l, d[3] / l }
  end
  local axis = { 0, 0, 0 }
  for k = 1, #t - 2 do
    local u, w = sub(t[k + 1], t[k]), sub(t[k + 2], t[k + 1])
    local c = { u[2] * w[3] - u[3] * w[2], u[3] * w[1] - u[1] * w[3], u[1] * w[2] - u[2] * w[1] }
    for i = 1, 3 do axis[i] = axis[i] + c[i] end
  end
  local la = norm(axis)
  if la == 0 then return 0, { 0, 0, 1 } end
  axis = { axis[1] / la, axis[2] / la, axis[3] / la }
  local function project(v)
    local a = dot(v, axis)
    return { v[1] - a * axis[1], v[2] - a * axis[2], v[3] - a * axis[3] }
  end
  local angle = 0
  for k = 1, #t - 1 do
    local p, q = project(t[k]), project(t[k + 1])
    local c = { p[2] * q[3] - p[3] * q[2], p[3] * q[1] - p[1] * q[3], p[1] * q[2] - p[2] * q[1] }
    angle = angle + math.atan(dot(c, axis), dot(p, q))
  end
  return math.abs(angle) / (2 * math.pi), axis
end

-- Local maxima of a series above a threshold (e.g. curvature peaks where a
-- rod buckles or loops). Returns the indices.
function analysis.peaks(v, threshold)
  local out = {}
  for i = 2, #v - 1 do
    if v[i] > threshold and v[i] >= v[i - 1] and v[i] > v[i + 1] then out[#out + 1] = i end
  end
  return out
end

return analysis
