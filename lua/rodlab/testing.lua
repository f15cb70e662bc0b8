-- A small check harness for tests/lua/*.lua: checks count and go on, and
-- report() prints "name: N passed, N failed" and raises an error if any failed.
local testing = {}

function testing.new(name)
  local t = { name = name, passed = 0, failed = 0 }

  function t.check(cond, what)
    if cond then
      t.passed = t.passed + 1
    else
      t.failed = t.failed + 1
      io.stderr:write(string.format("FAIL %s: %s\n", name, what))
    end
    return cond
  end

  -- |got - want| <= tol * max(1, |want|) when rel, else <= tol.
  function t.close(got, want, tol, what, rel)
    local ok = type(got) == "number" and got == got
    local err = ok and math.abs(got - want) or math.huge
    local bound = rel and tol * math.abs(want) or tol
    return t.check(ok and err <= bound,
      string.format("%s: got %.10g, want %.10g (tol %g%s)", what, tonumber(got) or 0 / 0,
        want, tol, rel and " relative" or ""))
  end

  -- f() must fail with a message that holds text (plain) and names the
  -- calling script and a line: the error is reported where the user wrote it.
  function t.fails(f, text)
    local script = debug.getinfo(2, "S").short_src
    local ok, msg = pcall(f)
    t.check(not ok, "expected an error containing: " .. text)
    if ok then return end
    t.check(msg:find(text, 1, true) ~= nil, ("message %q lacks %q"):format(msg, text))
    t.check(msg:find(script, 1, true) and msg:find(":%d+:"), "message names the script line: " .. msg)
  end

  function t.report()
    print(string.format("%s: %d passed, %d failed", name, t.passed, t.failed))
    if t.failed > 0 then error(name .. ": " .. t.failed .. " check(s) failed", 0) end
  end

  return t
end

return testing
