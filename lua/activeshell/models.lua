-- Activation rules: springs change K when a per-spring quantity (curvature by
-- default) crosses a threshold. The core detects crossings in C; the rule
-- decides in Lua, once per step, for the batch of springs that crossed.
local util = require "activeshell.util"
local M = {}

local function num(o, k, default)
  local v = o[k]
  if v == nil then v = default end
  return util.check("rule", k, v, "finite")
end

-- A two-state rule:
--   below    K given to a spring whose quantity is below the threshold
--   above    K given above it, to a spring switched below (nil or "rest": back to K0)
--   reversible  false: a spring switched below stays switched (model 1)
--   band     optional hysteresis half-width: switch below at chi_c - band,
--            back above at chi_c + band (a remedy for chattering)
-- A batch of crossings through a threshold rule: a spring going below
-- softens to k.below (once); with k.reversible, one going above returns
-- to K0 (k.above "rest" or nil) or to k.above.
local function switch_batch(rule, K, K0, excited, k, ids, dirs)
  for i = 1, #ids do
    local id, d = ids[i], dirs[i]
    if d < 0 then
      if not excited[id] then
        excited[id] = true
        K[id] = k.below
        rule.switches = rule.switches + 1
      end
    elseif k.reversible and excited[id] ~= false then
      if k.above == "rest" or k.above == nil then
        if excited[id] then K[id] = K0[id]; rule.switches = rule.switches + 1 end
      else
        K[id] = k.above
        rule.switches = rule.switches + 1
      end
      excited[id] = false
    end
  end
end

-- A watch function passing on only the crossings in direction dir.
local function one_way(apply, dir)
  return function(sh, ids, dirs)
    local o_ids, o_dirs = {}, {}
    for i = 1, #ids do if dirs[i] == dir then o_ids[#o_ids + 1] = ids[i]; o_dirs[#o_dirs + 1] = dir end end
    apply(sh, o_ids, o_dirs)
  end
end

function M.threshold(o)
  o = util.strict_options("models.threshold", o, { quantity = "string", name = "string", reversible = "boolean",
    chi_c = "any", below = "any", above = "any", band = "any" })
  local chi_c = num(o, "chi_c", 0.05)
  local below = num(o, "below", 0.05)
  if below < 0 then util.misuse("rule: below must be >= 0") end
  local above = o.above
  if above ~= nil and above ~= "rest" then
    above = num(o, "above")
    if above < 0 then util.misuse("rule: above must be >= 0") end
  end
  local reversible = o.reversible ~= false
  local band = num(o, "band", 0)
  local quantity = o.quantity or "curvature"
  if quantity ~= "curvature" and quantity ~= "length" and quantity ~= "strain" and quantity ~= "tension" then
    util.misuse("rule: quantity must be curvature, length, strain or tension (got %s)", util.describe(quantity))
  end
  if band < 0 then util.misuse("rule: band must be >= 0 (got %g)", band) end
  -- a curvature is never negative: below a negative threshold no spring
  -- ever goes, and the rule would do nothing, silently
  if quantity == "curvature" and chi_c - band < 0 then
    if band > 0 then
      util.misuse("rule: chi_c - band must be >= 0 (got chi_c=%g, band=%g): a curvature is never below %g, so no spring would switch",
        chi_c, band, chi_c - band)
    end
    util.misuse("rule: chi_c must be >= 0 (got %g): a curvature is never negative, so no spring would switch", chi_c)
  end
  local rule = { name = o.name or "threshold", chi_c = chi_c, switches = 0 }
  local rule_k = { below = below, above = above, reversible = reversible }

  function rule.install(self, s)
    util.colon("rule:install", self)
    util.check("rule:install", "the shell", s, "shell")
    local K, K0 = s.K, s.K0
    local excited = {}
    self.excited = excited -- the rule's memory, for state() / restore()
    local function apply(sh, ids, dirs) switch_batch(self, K, K0, excited, rule_k, ids, dirs) end
    if band > 0 then
      -- two watches: down-crossings of chi_c - band, up-crossings of chi_c + band
      self.ids = {
        s:watch { quantity = quantity, threshold = chi_c - band, name = self.name .. ":down", fn = one_way(apply, -1) },
        s:watch { quantity = quantity, threshold = chi_c + band, name = self.name .. ":up", fn = one_way(apply, 1) },
      }
    else
      self.ids = { s:watch { quantity = quantity, threshold = chi_c, name = self.name, fn = apply } }
    end
    self.shell = s
    return self.ids[1]
  end
  -- rule:remove(): takes the rule's watches off the shell it was installed on
  function rule.remove(self)
    util.colon("rule:remove", self)
    if self.shell then for _, id in ipairs(self.ids or {}) do self.shell:remove(id) end end
    self.ids, self.shell = nil, nil
  end
  -- Checkpoints: state() is the rule's memory (springs switched below, on;
  -- switched back, off; the switch count); restore(t) puts it back into
  -- the rule installed on a loaded shell.
  function rule.state(self)
    util.colon("rule:state", self)
    local on, off = {}, {}
    for id, e in pairs(self.excited or {}) do
      if e then on[#on + 1] = id else off[#off + 1] = id end
    end
    table.sort(on); table.sort(off)
    return { switches = self.switches, on = on, off = off }
  end
  function rule.restore(self, t)
    util.colon("rule:restore", self)
    local ex = self.excited
    if not ex then util.misuse("rule:restore: install the rule on the shell first") end
    if type(t) ~= "table" or math.type(t.switches) ~= "integer" or type(t.on) ~= "table" or type(t.off) ~= "table" then
      util.misuse("rule:restore: not a saved rule state")
    end
    if t.switches < 0 then
      util.misuse("rule:restore: switches must be >= 0 (got %d)", t.switches)
    end
    -- every id checked before the rule's memory is touched
    local ns = self.shell and self.shell.ns or math.maxinteger
    for _, list in ipairs { t.on, t.off } do
      for _, id in ipairs(list) do
        if math.type(id) ~= "integer" or id < 1 or id > ns then
          util.misuse("rule:restore: spring ids must be integers in 1..%d (got %s)", ns,
            util.describe(id))
        end
      end
    end
    for id in pairs(ex) do ex[id] = nil end
    for _, list in ipairs { t.on, t.off } do
      for _, id in ipairs(list) do ex[id] = list == t.on end
    end
    self.switches = t.switches
  end
  return rule
end

-- A model's spring constant option, K_low or K_high, checked under its
-- own name (threshold's check said "rule: above must be >= 0" for
-- model3{K_high = -5}).
local function spring_constant(fname, o, k)
  local v = o[k]
  if v == nil then return end
  util.check(fname, k, v, "finite")
  if v < 0 then util.misuse("%s: %s must be >= 0 (got %g)", fname, k, v) end
end

-- Model 1: K -> K_low below chi_c, irreversibly.
function M.model1(o)
  o = util.strict_options("models.model1", o, { chi_c = "any", K_low = "any" })
  spring_constant("models.model1", o, "K_low")
  return M.threshold { name = "model1", chi_c = o.chi_c or 0.05, below = o.K_low or 0.05,
    reversible = false }
end

-- Model 2: K -> K_low below chi_c, back to K_eq above.
function M.model2(o)
  o = util.strict_options("models.model2", o, { chi_c = "any", K_low = "any", band = "any" })
  spring_constant("models.model2", o, "K_low")
  return M.threshold { name = "model2", chi_c = o.chi_c or 0.05, below = o.K_low or 0.05,
    above = "rest", reversible = true, band = o.band }
end

-- Model 3: K -> K_low below chi_c, K -> K_high above.
function M.model3(o)
  o = util.strict_options("models.model3", o, { chi_c = "any", K_low = "any", K_high = "any", band = "any" })
  spring_constant("models.model3", o, "K_low")
  spring_constant("models.model3", o, "K_high")
  return M.threshold { name = "model3", chi_c = o.chi_c or 0.05, below = o.K_low or 0.2,
    above = o.K_high or 5, reversible = true, band = o.band }
end

-- A rule that does nothing (the benchmark's baseline).
function M.none()
  return { name = "none", switches = 0, install = function() end }
end

return M
