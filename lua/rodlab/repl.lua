-- What the REPL (src/cli/repl.c) does in Lua: results printed readably,
-- help(x) with the documented signature, Tab completion. The help text is
-- docs/lua-api.md, docs/output.md and docs/analysis.md themselves, read
-- when first asked for: a "### name" section gives the signature (its
-- indented lines, or the heading itself when it holds the parentheses) and
-- the first paragraph; so does a "**`name(...)`**: text" paragraph and a
-- table row "| `name(...)` | text |" (the Lua library modules' functions);
-- a "### rod fields" section lists the fields (`rod.n`, ...) that Tab
-- completes. tests/lua/test_repl.lua checks that every function and method
-- of the module has a section, and every documented field exists.
local repl = {}

-- { ["rodlab.rod"] = "rod", ... }: a userdata type by the name the docs use.
local doc_type = { ["rodlab.rod"] = "rod", ["rodlab.sim"] = "sim", ["rodlab.wave"] = "wave",
                   ["rodlab.h5file"] = "file" }
repl.doc_type = doc_type

---------------------------------------------------------------- printing

local function is_ident(s)
  return type(s) == "string" and s:match("^[%a_][%w_]*$") ~= nil
end

local function scalar(v)
  if type(v) == "string" then return string.format("%q", v) end
  return tostring(v)
end

local function sorted_keys(t, n)
  local keys = {}
  for k in next, t do
    if not (math.type(k) == "integer" and k >= 1 and k <= n) then keys[#keys + 1] = k end
  end
  table.sort(keys, function(a, b)
    local ta, tb = type(a), type(b)
    if ta ~= tb then return ta < tb end
    if ta == "number" or ta == "string" then return a < b end
    return tostring(a) < tostring(b)
  end)
  return keys
end

local MAX_DEPTH, WIDTH = 4, 78
-- the entries a table shows before it says how many it left out
repl.max_items = 40

-- The text of v, nested tables indented by indent; seen guards cycles.
local function render(v, indent, depth, seen)
  if type(v) ~= "table" then return scalar(v) end
  local mt = getmetatable(v)
  if mt and mt.__tostring then return tostring(v) end
  if seen[v] then return "<cycle: " .. tostring(v) .. ">" end
  if depth >= MAX_DEPTH then return "{...}" end
  seen[v] = true
  local n = rawlen(v)
  local items, shown = {}, 0
  for i = 1, math.min(n, repl.max_items) do
    items[#items + 1] = render(rawget(v, i), indent .. "  ", depth + 1, seen)
    shown = shown + 1
  end
  local keys = sorted_keys(v, n)
  for _, k in ipairs(keys) do
    if shown >= repl.max_items then break end
    local name = is_ident(k) and k or "[" .. scalar(k) .. "]"
    items[#items + 1] = name .. " = " .. render(rawget(v, k), indent .. "  ", depth + 1, seen)
    shown = shown + 1
  end
  seen[v] = nil
  local total = n + #keys
  if total > shown then
    items[#items + 1] = ("... %d more (%d entries; repl.max_items = %d)"):format(total - shown, total, repl.max_items)
  end
  if #items == 0 then return "{}" end
  local flat = "{ " .. table.concat(items, ", ") .. " }"
  if #flat + #indent <= WIDTH and not flat:find("\n") then return flat end
  return "{\n" .. indent .. "  " .. table.concat(items, ",\n" .. indent .. "  ") .. "\n" .. indent .. "}"
end

-- The text of a REPL result: tables nested and sorted, strings as written.
function repl.format(v)
  if type(v) == "string" then return v end
  return render(v, "", 0, {})
end

-- Prints the results of a command, tab-separated as print does.
function repl.show(...)
  local out = {}
  for i = 1, select("#", ...) do out[i] = repl.format((select(i, ...))) end
  print(table.concat(out, "\t"))
end

---------------------------------------------------------------- the docs

-- The docs directory next to the Lua library (source tree or install).
local function docs_dir()
  local file = package.searchpath("rodlab.repl", package.path)
  local lua = file and file:match("^(.*)/rodlab/repl%.lua$")
  return lua and lua .. "/../docs"
end

local DOC_FILES = { "lua-api.md", "output.md", "analysis.md" }

-- Parses the sections of one markdown file into topics[name].
local function parse(text, file, topics, fields, order)
  local lines = {}
  for line in (text .. "\n"):gmatch("([^\n]*)\n") do lines[#lines + 1] = line end
  local i, section = 1, nil
  while i <= #lines do
    local title = lines[i]:match("^### (.+)$")
    if title then
      local sig, para = {}, {}
      local j = i + 1
      if title:find("(", 1, true) then sig[1] = title end
      while j <= #lines and lines[j] == "" do j = j + 1 end
      -- the signature: indented lines, continuations indented further
      while j <= #lines and lines[j]:match("^    +%S") do
        sig[#sig + 1] = lines[j]:sub(5)
        j = j + 1
      end
      while j <= #lines and lines[j] == "" do j = j + 1 end
      while j <= #lines and lines[j] ~= "" and not lines[j]:match("^#") and
            not lines[j]:match("^```") do
        para[#para + 1] = lines[j]
        j = j + 1
      end
      local topic = { title = title, signature = sig, text = table.concat(para, "\n"),
                      file = file }
      -- the heading's name, every name a signature line starts with, and
      -- each field of a "rod fields" section
      local names = { title:match("^([%w_]+[.:][%w_.:]+)") }
      for _, s in ipairs(sig) do names[#names + 1] = s:match("^([%w_.:]+)[%s{(]") end
      local owner = title:match("^(%a+) fields$")
      if owner then
        fields[owner] = fields[owner] or {}
        for name in topic.text:gmatch("`" .. owner .. "%.([%w_]+)`") do
          fields[owner][#fields[owner] + 1] = name
          names[#names + 1] = owner .. "." .. name
        end
      end
      for _, name in ipairs(names) do
        if not topics[name] then
          topics[name] = topic
          order[#order + 1] = name
        end
      end
      i = j
    else
      -- "**`name(...)`**: text" or "| `name(...)` | text |": a library function
      local sig, text = lines[i]:match("^%*%*`([%w_.:]+%b())`%*%*:?%s*(.*)$")
      if not sig then sig, text = lines[i]:match("^| `([%w_.:]+%b())`[^|]*| (.-) |$") end
      local name = sig and sig:match("^[%w_.:]+")
      if name and name:find("[.:]") and not topics[name] then
        local para = { text }
        local j = i + 1
        while not lines[i]:match("^|") and j <= #lines and lines[j] ~= "" and not lines[j]:match("^[#`|]") do
          para[#para + 1] = lines[j]
          j = j + 1
        end
        topics[name] = { title = section or name, signature = { sig }, text = table.concat(para, "\n"), file = file }
        order[#order + 1] = name
      end
      section = lines[i]:match("^##+ (.+)$") or section
      i = i + 1
    end
  end
end

local docs -- { topics =, fields =, order = } once read

-- The parsed docs, or nil and why not.
function repl.docs()
  if docs then return docs end
  local dir = docs_dir()
  if not dir then return nil, "rodlab's Lua library is not on package.path" end
  local d = { topics = {}, fields = {}, order = {} }
  for _, name in ipairs(DOC_FILES) do
    local ok, f = pcall(io.open, dir .. "/" .. name)
    if not ok or not f then return nil, "cannot read " .. dir .. "/" .. name end
    parse(f:read("a"), "docs/" .. name, d.topics, d.fields, d.order)
    f:close()
  end
  docs = d
  return docs
end

---------------------------------------------------------------- objects

-- The methods table of a rodlab userdata type: the __index table, or the
-- table the __index function looks methods up in (its first upvalue).
local function methods_of(mt)
  local index = mt and rawget(mt, "__index")
  if type(index) == "table" then return index end
  if type(index) == "function" and debug and debug.getupvalue then
    local _, up = debug.getupvalue(index, 1)
    if type(up) == "table" then return up end
  end
end

-- Every documented name of a value: function -> "rodlab.sim", "sim:run".
local function names_of_functions()
  local names = {}
  local function walk(t, prefix, depth)
    for k, v in pairs(t) do
      if type(k) == "string" then
        if type(v) == "function" then names[v] = names[v] or prefix .. k
        elseif type(v) == "table" and depth < 2 then walk(v, prefix .. k .. ".", depth + 1) end
      end
    end
  end
  if rodlab then walk(rodlab, "rodlab.", 0) end
  -- the Lua library modules loaded so far, by the names their docs use
  -- (whirling.run, plot.energy)
  for mod, t in pairs(package.loaded) do
    local short = type(mod) == "string" and mod:match("^rodlab%.([%w_]+)$")
    if short and type(t) == "table" and t ~= rodlab then
      for k, v in pairs(t) do
        if type(k) == "string" and type(v) == "function" then names[v] = names[v] or short .. "." .. k end
      end
    end
  end
  local reg = debug and debug.getregistry and debug.getregistry()
  for mtname, short in pairs(doc_type) do
    local m = reg and methods_of(reg[mtname])
    if m then
      for k, v in pairs(m) do
        if type(v) == "function" then names[v] = short .. ":" .. k end
      end
    end
  end
  return names
end

-- The docs' name of a userdata's type ("rod"), if it is a rodlab object.
local function type_of(v)
  local mt = getmetatable(v)
  return type(mt) == "table" and doc_type[rawget(mt, "__name")] or nil
end

---------------------------------------------------------------- help

local function topic_text(t)
  local out = {}
  for _, s in ipairs(t.signature) do out[#out + 1] = "  " .. s end
  if t.text ~= "" then out[#out + 1] = t.text end
  out[#out + 1] = "(" .. t.file .. ", \"" .. t.title .. "\")"
  return table.concat(out, "\n")
end

-- The overview: every topic, by the part before its '.' or ':'.
local function overview(d)
  local groups, heads = {}, {}
  for _, name in ipairs(d.order) do
    local head = name:match("^(.-)[.:][%w_]+$") or name
    if not groups[head] then
      groups[head] = {}
      heads[#heads + 1] = head
    end
    table.insert(groups[head], name)
  end
  local out = { "help(x) or help(\"name\") shows the signature of a function, a method or an",
                "object's type, from docs/lua-api.md and docs/output.md:" }
  for _, head in ipairs(heads) do out[#out + 1] = "  " .. table.concat(groups[head], "  ") end
  return table.concat(out, "\n")
end

-- The help text of x: a name, a function, a rodlab object, or nothing.
function repl.help_text(x)
  local d, why = repl.docs()
  if not d then return "help: " .. why end
  if x == nil or x == repl.help then return overview(d) end
  local name = x
  if type(x) == "function" then
    name = names_of_functions()[x]
    if not name then return "help: this function is not part of the documented API" end
  elseif type(x) == "userdata" or type(x) == "table" then
    local short = type_of(x) or (x == rodlab and "rodlab")
    if not short then return "help: " .. tostring(x) .. " is not a rodlab object" end
    local out = {}
    for _, n in ipairs(d.order) do
      if n:match("^" .. short .. "[.:]") then
        local t = d.topics[n]
        local sig = t.signature[1]
        out[#out + 1] = sig and sig:find(n, 1, true) and sig or n
      end
    end
    return table.concat(out, "\n")
  elseif type(x) ~= "string" then
    return "help: no help for a " .. type(x)
  end
  local t = d.topics[name]
  if not t then return ("help: no topic '%s'; help() lists them"):format(name) end
  return topic_text(t)
end

-- help(x) prints the help of x; `help` alone, printed, shows the overview.
repl.help = setmetatable({}, {
  __call = function(_, x) print(repl.help_text(x)) end,
  __tostring = function() return repl.help_text() end,
  __name = "help",
})

---------------------------------------------------------------- completion

-- The value at path "a.b.c" from _G, through tables and the __index tables
-- of their metatables; never runs a metamethod.
local function resolve(path)
  local v = _G
  for part in path:gmatch("[^.:]+") do
    if type(v) == "table" then
      local found = rawget(v, part)
      local mt = getmetatable(v)
      while found == nil and type(mt) == "table" and type(rawget(mt, "__index")) == "table" do
        found = rawget(rawget(mt, "__index"), part)
        mt = getmetatable(rawget(mt, "__index"))
      end
      v = found
    elseif type_of(v) then
      local m = methods_of(getmetatable(v))
      v = m and rawget(m, part)
    else
      return nil
    end
    if v == nil then return nil end
  end
  return v
end

-- The names Tab may complete after v: its keys (and those of its __index
-- tables), for a rodlab object its methods and documented fields, for a
-- string (after ':') the string methods; a number has none.
local function members(v, methods_only)
  local out, seen = {}, {}
  if type(v) == "string" then v = methods_only and string or nil end
  local function add(name, value)
    if is_ident(name) and not seen[name] and (not methods_only or type(value) == "function") then
      seen[name] = true
      out[#out + 1] = name
    end
  end
  local t, depth = v, 0
  while type(t) == "table" and depth < 8 do
    for k, x in next, t do add(k, x) end
    local mt = getmetatable(t)
    t = type(mt) == "table" and rawget(mt, "__index") or nil
    depth = depth + 1
  end
  local short = type_of(v)
  if short then
    local m = methods_of(getmetatable(v))
    for k, x in pairs(m or {}) do add(k, x) end
    local d = repl.docs()
    if not methods_only and d and d.fields[short] then
      for _, f in ipairs(d.fields[short]) do add(f, true) end
    end
  end
  table.sort(out)
  return out
end

-- The completions of text ("sim.st", "rodlab.ro", "rod:mo", "pri").
function repl.complete(text)
  local head, sep, word = text:match("^(.*)([.:])([%w_]*)$")
  local v
  -- a '.' or ':' after no name ("(5):", "t[1]."): nothing to complete
  if head == "" then return {} end
  if head then v = resolve(head) else v, word, head, sep = _G, text, "", "" end
  if v == nil then return {} end
  local out = {}
  for _, name in ipairs(members(v, sep == ":")) do
    if name:sub(1, #word) == word then out[#out + 1] = head .. sep .. name end
  end
  return out
end

return repl
