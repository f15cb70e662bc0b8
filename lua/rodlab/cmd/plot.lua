-- rodlab plot FILE.h5 [FILE.h5 ...] WHAT -o OUT.png|.svg|.pdf|.eps [name=value ...]
-- Draws one kind of plot (lua/rodlab/plot.lua) of a run's output file;
-- `compare` takes several files. --help lists every kind and option. An
-- argument that names an existing file is a file, even with an = in it (a
-- sweep's case files are named mu=8.9e-8_sigma=1e4.h5), and so is every
-- argument after --.
-- Mistakes on the command line, options that do not fit the file (a node
-- the rod lacks) included, print the message and the usage and exit 2; a
-- file that cannot be read or a failing gnuplot exits 1. No traceback.
local rodlab = require("rodlab")
local plot = require("rodlab.plot")

local synopsis = "usage: rodlab plot FILE.h5 WHAT -o OUT.png|.svg|.pdf|.eps [name=value ...] [-- FILE.h5 ...]\n"
  .. "       rodlab plot FILE.h5 FILE.h5 ... compare -o OUT.png|.svg|.pdf|.eps [name=value ...]"

-- The full help: the synopsis, every kind and every option with its kinds.
local function help()
  local L = { synopsis, "", "WHAT:" }
  local order, kinds = {}, {}
  for _, k in ipairs(plot.list) do
    L[#L + 1] = string.format("  %-10s %s", k.name, k.about)
    for _, name in ipairs(k.options) do
      if not kinds[name] then order[#order + 1], kinds[name] = name, {} end
      table.insert(kinds[name], k.name)
    end
  end
  L[#L + 1] = ""
  L[#L + 1] = "Options, name=value (the kinds each applies to in brackets):"
  for _, name in ipairs(order) do
    local o = plot.options[name]
    local lhs = name .. "=" .. o.value
    -- a long name=value gets its description on the next line
    L[#L + 1] = string.format(#lhs > 24 and "  %s\n  %-24s %s [%s]" or "  %-24s%s %s [%s]", lhs, "", o.about,
      table.concat(kinds[name], ", "))
  end
  L[#L + 1] = ""
  L[#L + 1] = "An argument naming an existing file is a file (mu=8.9e-8.h5 too), and so is every one after --."
  L[#L + 1] = "Exit status: 0 drawn, 1 a file could not be read or gnuplot failed, 2 bad command line."
  return table.concat(L, "\n")
end

-- A mistake on the command line: the message and the usage, exit status 2.
local function usage_error(msg)
  io.stderr:write("rodlab: ", msg, "\n", synopsis, "\nTry 'rodlab plot --help' for the kinds and options.\n")
  os.exit(2)
end

-- A failure while reading or drawing: the message without the Lua position
-- of the library function that raised it, exit status 1.
local function runtime_error(msg)
  io.stderr:write("rodlab: plot: ", (tostring(msg):gsub("^[^\n:]+:%d+: ", "")), "\n")
  os.exit(1)
end

-- A comma list of items parsed by one, or nil if any item fails.
local function list_of(one)
  return function(v)
    local out = {}
    for item in v:gmatch("[^,]+") do
      local x = one(item)
      if x == nil then return nil end
      out[#out + 1] = x
    end
    return #out > 0 and out or nil
  end
end
local function integer(v) local n = tonumber(v) return n and math.tointeger(n) end
local function word(v) return v ~= "" and v or nil end

-- The value of name=value by the option's type (plot.options), or nil.
local parse = {
  integer = integer, integers = list_of(integer), number = tonumber, numbers = list_of(tonumber),
  boolean = function(v) return ({ ["true"] = true, ["false"] = false })[v] end,
  axis = word, plane = word, component = word, strings = list_of(word),
  text = function(v) return v end, size = word, font = word,
}

-- Whether a names a file that exists (then it is no option).
local function exists(a)
  local f = io.open(a, "r")
  if f then f:close() end
  return f ~= nil
end

-- positional: the words before --; after: the files after it
local positional, after, out, opts = {}, nil, nil, {}
local i = 1
while i <= #arg do
  local a = arg[i]
  if after then
    after[#after + 1] = a
  elseif a == "--" then
    after = {}
  elseif a:find("=", 1, true) and exists(a) then
    positional[#positional + 1] = a
  elseif a == "-h" or a == "--help" then
    print(help())
    return
  elseif a == "-o" then
    out = arg[i + 1] or usage_error("plot: -o needs a file name")
    i = i + 1
  elseif a:find("=", 1, true) then
    local k, v = a:match("^([%w_]+)=(.*)$")
    local o = k and plot.options[k]
    if not o then usage_error("plot: unknown option '" .. a .. "'") end
    local x = parse[o.type](v)
    if x == nil then usage_error(string.format("plot: %s=%s: expected %s", k, v, o.value)) end
    opts[k] = x
  elseif a:sub(1, 1) == "-" and #a > 1 then
    usage_error("plot: unknown option '" .. a .. "'")
  else
    positional[#positional + 1] = a
  end
  i = i + 1
end
-- WHAT is the last word before -- (the files after it follow it)
local what = table.remove(positional)
table.move(after or {}, 1, #(after or {}), #positional + 1, positional)
if not what or #positional < 1 or not out then usage_error("plot: needs FILE.h5, WHAT and -o OUT") end
local fn = plot.kinds[what] or usage_error("plot: unknown plot '" .. what .. "'")
if what ~= "compare" and #positional > 1 then
  usage_error(string.format("plot: %s takes one file (got %d); compare draws several", what, #positional))
end
local bad = plot.output_problem(out)
if bad then usage_error("plot: -o " .. bad) end

local files = {}
for k, path in ipairs(positional) do
  local ok, f = pcall(rodlab.open, path)
  if not ok then runtime_error(f) end
  files[k] = f
end
-- a file whose contents are not what the layout says raises (exit 1); an
-- option that does not fit the file is a usage error (exit 2)
local read, ok, msg = pcall(plot.check, files, what, opts, out)
if not read then runtime_error(ok) end
if not ok then usage_error(msg) end
local drawn, err = pcall(fn, what == "compare" and files or files[1], out, opts)
for _, f in ipairs(files) do f:close() end
if not drawn then runtime_error(err) end
print("wrote " .. out)
