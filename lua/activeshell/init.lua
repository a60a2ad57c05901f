-- activeshell: the Lua side of the library. `local shell = require "activeshell"`
-- gives the core (shell.globe) and the helpers written in Lua: argument
-- parsing, pressure protocols, stopping criteria, the paper's models, output.
local core = require "activeshell.core"

local shell = {
  version = core.version,
  globe = core.globe,
  interrupt = core.interrupt,
  load = core.load, -- shell.load(path) -> shell, extra (a checkpoint; s:save writes one); see below
  now = core.now, -- monotonic wall clock (s)
  max_threads = core.max_threads, -- processors OpenMP sees (0: a build without OpenMP); see s.threads
  methods = core.methods, -- add methods here to extend every shell
}

shell.args = require "activeshell.args"
shell.protocol = require "activeshell.protocol"
shell.stop = require "activeshell.stop"
shell.models = require "activeshell.models"
shell.output = require "activeshell.output"
shell.paper = require "activeshell.paper"
shell.checkpoint = require "activeshell.checkpoint"
shell.load = shell.checkpoint.load_file -- a FIFO is refused before it is opened
shell.util = require "activeshell.util"
shell.error = shell.util.error -- shell.error(msg [, {usage=true}]): the library's error object
shell.sweep = require "activeshell.sweep"
shell.vtk = require "activeshell.vtk"
shell.progress = require "activeshell.progress"
shell.isatty = core.isatty -- shell.isatty(fd): is fd a terminal?
shell.plot = require "activeshell.plot" -- gnuplot pictures: s:snapshot(path), s:plot{...}
shell.plot.install(core.methods)
shell.bisect = require "activeshell.bisect" -- locating discontinuities (critical pressures)
-- shell.help (activeshell.help: help, help(f), the REPL's global help) is
-- loaded when first asked for: its table of entries, some 85 kB, is
-- nothing a run needs (and a --max-memory cap counts it)
setmetatable(shell, { __index = function(t, k)
  if k == "help" then
    local help = require "activeshell.help"
    rawset(t, "help", help)
    return help
  end
end })

-- s:fractions() -> f_lat, f_long
function core.methods.fractions(s)
  shell.util.check("s:fractions", "the shell", s, "shell")
  return s:fraction("lat"), s:fraction("long")
end

-- s:observe() -> table of the observables the result line and CSV report
function core.methods.observe(s)
  shell.util.check("s:observe", "the shell", s, "shell")
  local f_lat, f_long = s:fractions()
  return {
    t = s.t, p = s.pressure, A = s:area(), V = s:volume(), AR = s:aspect(),
    D = s:pole_distance(), R_eq = s:equatorial_radius(),
    f_lat = f_lat, f_long = f_long, asym = s:asymmetry(),
    vmax = s:max_speed(), KE = s:kinetic_energy(), drift = (s:drift()),
  }
end

-- s:show([path]) draws the shell (s:snapshot, a PNG) and opens it in the
-- desktop's viewer when there is a display; it always prints the path, so
-- that a REPL session over ssh can fetch it.
function core.methods.show(s, path)
  shell.util.check("s:show", "the shell", s, "shell")
  shell.util.check("s:show", "path", path, "string?")
  path = path or ((os.getenv("TMPDIR") or "/tmp") .. "/activeshell-shape.png")
  s:snapshot(path)
  if os.getenv("DISPLAY") and shell.util.has_command("xdg-open") then
    os.execute("xdg-open " .. shell.util.quote(path) .. " >/dev/null 2>&1 &")
  end
  print("shape: " .. path)
  return path
end

return shell
