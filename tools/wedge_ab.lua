-- Bitwise A/B of the symmetric path (a maintainer's tool, not a test):
-- thousands of short wedge runs over sizes, pressures, rules, methods,
-- angles, poles and fix_drift, each printing its stop, message, hash,
-- steps, force evaluations, summed curvature and switches. Run it with
-- the build before a change to the wedge and with the build after, and
-- compare the two outputs: a change that claims the same bits must give
-- the same bytes (the wedge's rows by slots, docs/stability.md: 11,588
-- runs, about 8 minutes on one core).
--   ./activeshell tools/wedge_ab.lua [all|sizes|grid|random|extreme] [stride offset] > new.txt
--   diff old.txt new.txt
local shell = require "activeshell"
local part = arg and arg[1] or "all"
local N = 0
local stride = tonumber(arg and arg[2]) or 1
local offset = tonumber(arg and arg[3]) or 0
local function fmt(v) return type(v) == "number" and string.format("%.17g", v) or tostring(v) end
local function run_case(c)
  N = N + 1
  if (N - 1) % stride ~= offset then return end
  local desc = string.format("nt=%d np=%d p=%s rule=%s chi=%s int=%s ang=%s pole=%s fd=%s dt=%s steps=%d",
    c.nt, c.np, fmt(c.p), c.rule or "-", fmt(c.chi), c.int, c.ang, c.pole, tostring(c.fd), fmt(c.dt), c.steps)
  local ok, err = pcall(function()
    local s = shell.globe{ntheta=c.nt, nphi=c.np, symmetry="axial", dt=c.dt}
    s.integrator = c.int
    s.angle = c.ang
    s.pole = c.pole
    s.fix_drift = c.fd
    s.pressure = c.p
    local rule
    if c.rule then
      local o = {chi_c = c.chi}
      if c.band then o.band = c.band end
      rule = shell.models[c.rule](o)
      rule:install(s)
    end
    local out = {}
    for seg = 1, c.segs or 1 do
      local r, st = s:run{max_steps=c.steps, steady=false}
      out[#out+1] = string.format("%s|%s|%s|%d|%d", tostring(r), tostring(st.message), s:hash(), st.steps, st.force_evals)
      if r ~= "steps" then break end
    end
    -- observables on the wedge after the run
    local cv = s.curvature
    local sum = 0
    for i = 1, #cv do sum = sum + cv[i] end
    out[#out+1] = "chi=" .. fmt(sum) .. " sw=" .. tostring(rule and rule.switches) .. " sym=" .. s.symmetry
    return table.concat(out, " ; ")
  end)
  print(desc .. " => " .. (ok and err or ("ERR " .. tostring(err))))
end

local ints = {"exp", "verlet", "euler", "gjf", "rk4"}
local rules = {false, "model1", "model2", "model3"}

if part == "all" or part == "sizes" then
  -- every ntheta 3..70 with several nphi, one active and one passive config each
  local nphis = {4, 6, 8, 12, 28, 64, 130, 300}
  for nt = 3, 70 do
    for k, np in ipairs(nphis) do
      run_case{nt=nt, np=np, p=0.05, rule="model1", chi=0.11, int=ints[(nt + k) % 5 + 1], ang="exact", pole="circle", fd=false, dt=1e-3, steps=2000}
      run_case{nt=nt, np=np, p=(k % 2 == 0) and 0 or 0.3, rule=nil, chi=nil, int=ints[(nt + k + 2) % 5 + 1], ang=(k % 3 == 0) and "chord" or "exact", pole=(nt % 2 == 0) and "ring" or "circle", fd=(k % 2 == 1), dt=2e-3, steps=2000}
    end
  end
end

if part == "all" or part == "grid" then
  -- the chunk edges: nr - 1 = ntheta - 2 quadrilaterals per meridian
  local nts = {3, 4, 5, 17, 18, 19, 33, 34, 35, 49, 50, 51}
  local ps = {0, 1e-4, 0.05, 0.5, -0.05, -0.3}
  for _, nt in ipairs(nts) do
    for _, np in ipairs {4, 10, 28, 64} do
      for ip, p in ipairs(ps) do
        for ir, rule in ipairs(rules) do
          for ii, int in ipairs(ints) do
            local ang = ((ip + ir + ii) % 2 == 0) and "exact" or "chord"
            local fd = ((ip + ii) % 3 == 0)
            local pole = ((ir + ii + np) % 2 == 0) and "ring" or "circle"
            run_case{nt=nt, np=np, p=p, rule=rule or nil, chi=(rule and (0.08 + 0.01 * ((ip + ii) % 5)) or nil),
                     int=int, ang=ang, pole=pole, fd=fd, dt=(int == "euler" or int == "rk4") and 1e-3 or 5e-3, steps=1500, segs=2}
          end
        end
      end
    end
  end
end

if part == "all" or part == "random" then
  math.randomseed(12345)
  for i = 1, 1500 do
    local nt = math.random(3, 70)
    local np = 2 * math.random(2, 150)
    local pr = math.random()
    local p = pr < 0.15 and 0 or (math.random() - 0.35) * 10 ^ (math.random(-5, 1))
    local rule = rules[math.random(1, 4)]
    run_case{nt=nt, np=np, p=p, rule=rule or nil, chi=rule and (0.02 + math.random() * 0.2) or nil,
             band=(rule == "model2" or rule == "model3") and math.random() < 0.3 and 0.005 or nil,
             int=ints[math.random(1, 5)], ang=math.random() < 0.6 and "exact" or "chord",
             pole=math.random() < 0.5 and "ring" or "circle", fd=math.random() < 0.4,
             dt=({1e-3, 2e-3, 5e-3, 1e-2, 2e-2})[math.random(1, 5)], steps=math.random(500, 4000)}
  end
end

if part == "all" or part == "extreme" then
  -- big turns, huge / negative pressures, divergence, large dt
  for _, nt in ipairs {3, 4, 5, 6} do
    for _, np in ipairs {4, 6, 8} do
      for _, p in ipairs {0, 0.05, 1, 5, 50, 1e3, 1e6, -1, -5, -50, -1e3} do
        for ii, int in ipairs(ints) do
          for ir, rule in ipairs(rules) do
            run_case{nt=nt, np=np, p=p, rule=rule or nil, chi=rule and 0.3 or nil, int=int,
                     ang=(ir % 2 == 0) and "chord" or "exact", pole=((ii + ir) % 2 == 0) and "ring" or "circle",
                     fd=(ii % 2 == 0), dt=({1e-2, 5e-2, 0.2})[(ir + ii) % 3 + 1], steps=3000}
          end
        end
      end
    end
  end
  for _, nt in ipairs {15, 18, 34, 70} do
    for _, np in ipairs {4, 28, 100} do
      for _, p in ipairs {10, 1e3, 1e8, -10, -1e3} do
        for ii, int in ipairs(ints) do
          run_case{nt=nt, np=np, p=p, rule="model3", chi=0.11, int=int, ang="exact", pole="circle", fd=(ii % 2 == 1), dt=1e-2, steps=3000}
          run_case{nt=nt, np=np, p=p, rule="model1", chi=0.11, int=int, ang="exact", pole="ring", fd=(ii % 2 == 0), dt=0.1, steps=3000}
        end
      end
    end
  end
end
io.stderr:write(N, " cases\n")
