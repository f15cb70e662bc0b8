-- The data file of the reproduction report (rodlab.report): a Lua chunk
-- `return { ... }` of plain values, what collect found and render needs.
-- Floats are written by %.17g and keep a point, so each reads back as the
-- same number of the same subtype and renders as it did.
local data = {}

local KEYWORDS = {}
for w in ("and break do else elseif end false for function goto if in local nil not or repeat return " ..
          "then true until while"):gmatch("%a+") do KEYWORDS[w] = true end

-- The source of v, appended to out; `where` names v in an error.
local function literal(v, indent, out, where)
  local t = type(v)
  if math.type(v) == "integer" then out[#out + 1] = string.format("%d", v)
  elseif t == "number" then
    local s = v ~= v and "0/0" or v == math.huge and "1/0" or v == -math.huge and "-1/0"
      or string.format("%.17g", v)
    out[#out + 1] = s:find("[.e/]") and s or s .. ".0"
  elseif t == "string" then out[#out + 1] = string.format("%q", v)
  elseif t == "boolean" then out[#out + 1] = tostring(v)
  elseif t == "table" then
    local n, keys = 0, {}
    while v[n + 1] ~= nil do n = n + 1 end
    for k in pairs(v) do
      if not (math.type(k) == "integer" and k >= 1 and k <= n) then keys[#keys + 1] = k end
    end
    table.sort(keys, function(a, b)
      if type(a) ~= type(b) then return type(a) == "number" end
      return a < b
    end)
    local inner = indent .. "  "
    out[#out + 1] = "{\n"
    for i = 1, n do
      out[#out + 1] = inner
      literal(v[i], inner, out, where .. "[" .. i .. "]")
      out[#out + 1] = ",\n"
    end
    for _, k in ipairs(keys) do
      out[#out + 1] = inner
      if type(k) == "string" and k:match("^[%a_][%w_]*$") and not KEYWORDS[k] then
        out[#out + 1] = k .. " = "
      else
        out[#out + 1] = "["
        literal(k, inner, out, where)
        out[#out + 1] = "] = "
      end
      literal(v[k], inner, out, where .. "." .. tostring(k))
      out[#out + 1] = ",\n"
    end
    out[#out + 1] = indent .. "}"
  else
    error(string.format("report: %s is a %s, which a data file cannot hold", where, t), 0)
  end
end

-- Writes data to path as Lua source.
function data.write(path, t)
  local out = { "-- The data of a reproduction report (lua/rodlab/report.lua): ",
                "`rodlab report --render-only FILE` renders it.\nreturn " }
  literal(t, "", out, "data")
  out[#out + 1] = "\n"
  local f <close> = assert(io.open(path, "w"))
  f:write(table.concat(out))
end

-- The data table of a data file, loaded with no access to anything.
function data.load(path)
  local chunk, err = loadfile(path, "t", {})
  if not chunk then error(err, 0) end
  local ok, t = pcall(chunk)
  if not ok or type(t) ~= "table" then
    error(path .. ": not a data file (" .. (ok and "it returns a " .. type(t) or tostring(t)) .. ")", 0)
  end
  return t
end

return data
