-- rodlab run h5same.lua a=FILE b=FILE: exit 0 if every dataset of a is in b
-- with the same shape and the same bits (and b has no other), else 1 with
-- the first difference. Attributes (the command line, the time) are not
-- compared.
local a, b = rodlab.open(rodlab.arg("a")), rodlab.open(rodlab.arg("b"))
local count = 0
local function bits(x) return string.pack("<d", x) end
local function same(x, y, where)
  if type(x) ~= type(y) then error(where .. ": shapes differ", 0) end
  if type(x) == "string" or x == nil then -- a string dataset's entries (nil: empty)
    if x ~= y then error(string.format("%s: %q vs %q", where, x, y), 0) end
    count = count + 1
    return
  end
  if type(x) == "number" then
    if bits(x) ~= bits(y) then error(string.format("%s: %a vs %a", where, x, y), 0) end
    count = count + 1
    return
  end
  if #x ~= #y then error(where .. ": " .. #x .. " vs " .. #y .. " entries", 0) end
  for i = 1, #x do same(x[i], y[i], where .. "[" .. i .. "]") end
end
local function walk(group)
  local _, la = a:list(group)
  local _, lb = b:list(group)
  local names = {}
  for name in pairs(la) do names[#names + 1] = name end
  for name in pairs(lb) do
    if not la[name] then error(group .. name .. " only in b", 0) end
  end
  table.sort(names)
  for _, name in ipairs(names) do
    local path = group .. name
    if la[name] ~= lb[name] then error(path .. " only in a, or of another kind in b", 0) end
    if la[name] == "group" then walk(path .. "/")
    elseif la[name] == "dataset" then same(a:read(path), b:read(path), path) end
  end
end
walk("/")
print(string.format("same: %d numbers", count))
