-- Runs `rodlab plot FILE KIND -o OUT` (lua/rodlab/cmd/plot.lua, in this
-- process: one start for all) for every file in dir=DIR and every kind, and
-- prints one line per case: the exit status, the file, the kind and what
-- the tool wrote to stderr (newlines as \n). For test_crafted.sh.
local dir, out = rodlab.arg("dir"), rodlab.arg("out")
local tool = assert(package.searchpath("rodlab.cmd.plot", package.path))
local main = assert(loadfile(tool))
local kinds = {}
for _, k in ipairs(require("rodlab.plot").list) do kinds[#kinds + 1] = k.name end
local names = {}
for name in io.popen("ls " .. dir):lines() do names[#names + 1] = name end

local exit = {} -- raised by the os.exit stand-in
local real_exit, real_stderr, real_print = os.exit, io.stderr, print
for _, name in ipairs(names) do
  for _, kind in ipairs(kinds) do
    local err = {}
    os.exit = function(n) error(setmetatable({ status = n }, exit), 0) end
    io.stderr = { write = function(self, ...) for _, s in ipairs { ... } do err[#err + 1] = tostring(s) end return self end }
    print = function() end
    arg = { [0] = tool, dir .. "/" .. name, kind, "-o", out }
    local ok, e = pcall(main, table.unpack(arg))
    os.exit, io.stderr, print = real_exit, real_stderr, real_print
    local status = ok and 0 or getmetatable(e) == exit and e.status or "raised"
    if not ok and getmetatable(e) ~= exit then err[#err + 1] = tostring(e) end
    io.write(string.format("%s %s %s %s\n", status, name, kind, (table.concat(err):gsub("\n", "\\n"))))
    collectgarbage()
  end
end
