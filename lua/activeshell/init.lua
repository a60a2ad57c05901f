-- activeshell: the Lua side of the library. `local shell = require "activeshell"`
-- gives the core (shell.globe) and the helpers written in Lua: argument
-- parsing, pressure protocols, stopping criteria, the paper's models, output.
local core = require "activeshell.core"

local shell = {
  version = core.version,
  globe = core.globe,
  interrupt = core.interrupt,
  methods = core.methods, -- add methods here to extend every shell
}

shell.args = require "activeshell.args"
shell.protocol = require "activeshell.protocol"
shell.stop = require "activeshell.stop"
shell.models = require "activeshell.models"
shell.output = require "activeshell.output"
shell.paper = require "activeshell.paper"

-- s:fractions() -> f_lat, f_long
function core.methods.fractions(s)
  return s:fraction("lat"), s:fraction("long")
end

-- s:observe() -> table of the observables the result line and CSV report
function core.methods.observe(s)
  local f_lat, f_long = s:fractions()
  return {
    t = s.t, p = s.pressure, A = s:area(), V = s:volume(), AR = s:aspect(),
    D = s:pole_distance(), R_eq = s:equatorial_radius(),
    f_lat = f_lat, f_long = f_long, asym = s:asymmetry(),
    vmax = s:max_speed(), KE = s:kinetic_energy(),
  }
end

return shell
