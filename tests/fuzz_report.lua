-- The fuzzers' report of a failing session (tests/fuzz_repl.lua,
-- fuzz_tty.lua): its files ({name, text}, the first the session's own)
-- kept in the folder keep ("" for none), one "not ok" line, and the
-- start of its standard error.
local util = shell.util
return function(keep, name, why, files, stderr)
  local kept = ""
  if keep ~= "" then
    util.mkdir_p(keep)
    for _, f in ipairs(files) do util.write_file(keep .. "/" .. f[1], f[2], { sync = false }) end
    kept = " (kept in " .. keep .. "/" .. files[1][1] .. ")"
  end
  print(("not ok - %s: %s%s"):format(name, why, kept))
  io.write("#   ", util.printable(stderr:sub(1, 400)), "\n")
end
