-- Running a scenario script in this process with its parameters given as a
-- table instead of the command line: rodlab.arg and rodlab.args see the
-- overrides (type-checked against the default like the command line's).
-- The script's return value (a result table for scenarios/thesis/*) is
-- returned. Used by the report and tests/lua/test_scenarios.lua.
local scenario = {}

function scenario.run(path, overrides)
  overrides = overrides or {}
  local arg_fn, args_fn = rodlab.arg, rodlab.args
  local used = {}
  rodlab.arg = function(name, default)
    local v = overrides[name]
    if v == nil then
      if default == nil then error("rodlab.arg: parameter '" .. name .. "' is required", 2) end
      return default
    end
    if default ~= nil and type(v) ~= type(default) then
      error(string.format("rodlab.arg: parameter '%s' must be a %s like its default, got %s",
        name, type(default), tostring(v)), 2)
    end
    used[name] = true
    return v
  end
  rodlab.args = function()
    local copy = {}
    for k, v in pairs(overrides) do copy[k] = v end
    return copy
  end
  local ok, result = pcall(dofile, path)
  rodlab.arg, rodlab.args = arg_fn, args_fn
  if not ok then error(result, 0) end
  for name in pairs(overrides) do
    if not used[name] then
      error(string.format("%s never read the parameter '%s'", path, name), 2)
    end
  end
  return result
end

-- The source tree's root, from this file's path (lua/rodlab/scenario.lua).
function scenario.root()
  local src = debug.getinfo(1, "S").source
  return src:match("^@(.*)/lua/rodlab/scenario%.lua$") or "."
end

return scenario
