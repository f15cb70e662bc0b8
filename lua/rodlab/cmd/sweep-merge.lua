-- rodlab sweep-merge NAME: write the results table NAME.h5 and NAME.csv of
-- the sweep whose output is NAME, from the records its cases left in NAME/
-- (after a job array whose last task did not get to write it, e.g. one that
-- was killed). A case without a record is "missing"; exit status 1 then.
local sweep = require("rodlab.sweep")
local usage = "usage: rodlab sweep-merge NAME   (NAME: the sweep's output, the folder of its cases)"
if arg[1] == "-h" or arg[1] == "--help" then
  print(usage)
  return
end
if #arg ~= 1 then
  io.stderr:write("rodlab: sweep-merge needs one NAME\n", usage, "\n")
  os.exit(2)
end
local name = arg[1]:gsub("/+$", "")
local t = sweep.merge(name)
local c = t.counts
print(string.format("wrote %s and %s: %d cases, %d done, %d skipped, %d failed, %d missing",
  t.path, t.csv, #t.rows, c.done, c.skipped, c.failed, c.missing))
if c.missing > 0 then os.exit(1) end
