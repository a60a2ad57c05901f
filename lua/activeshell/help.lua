-- Help at the REPL (./activeshell -i puts it in the global `help`) and in
-- scripts (shell.help): `help` alone shows how to begin; help(f) gives a
-- library function's or a shell method's one-line signature and meaning;
-- help("s:run") finds it by name, help(shell.output) lists a module and
-- help(s) a shell's methods. Every entry comes from the one table below,
-- which tests/test_help.lua holds to the library: an entry for every
-- public shell method and every function of a library module, and none
-- for a name that is not there, so it cannot go stale.
local util = require "activeshell.util"
local H = {}

-- name -> { signature, meaning }, or "= name" for a second name of the
-- same function (its entry is that name's). A method is "s:name", a
-- library function "shell.module.name".
H.entries = {
  -- the shell
  ["shell.globe"] = { "shell.globe{R=9, ntheta=15, nphi=28, dt=1e-3, zeta=6, m=1, integrator=\"exp\", threads=1, angle=\"exact\", fix_drift=false, symmetry=\"none\"} -> s",
    "a new shell: the ground-state sphere of ntheta-1 rings of nphi vertices and two poles (394 vertices, 812 springs by default)" },
  ["shell.load"] = "= shell.checkpoint.load_file",
  ["shell.interrupt"] = { "shell.interrupt(on)", "true stops a run at the next step boundary (reason interrupted), as Ctrl-C does; false clears it" },
  ["shell.now"] = { "shell.now() -> seconds", "a monotonic wall clock" },
  ["shell.max_threads"] = { "shell.max_threads() -> n", "the processors OpenMP sees (0 in a build without OpenMP); see s.threads" },
  ["shell.isatty"] = { "shell.isatty(fd) -> boolean", "whether the file descriptor fd (0, 1, 2) is a terminal" },
  ["shell.error"] = "= shell.util.error",
  ["shell.args"] = { "shell.args{key = {default, help}, ...} [, list] -> a", "parses the script's key=value arguments by the defaults' types; unknown keys and malformed values refused in one line; --help lists them" },
  -- stepping
  ["s:step"] = { "s:step([n=1]) -> reason, stats", "takes n steps (hooks and watches fire as in a run)" },
  ["s:run"] = { "s:run{tmax=, duration=, max_steps=, steady=true, vtol=, settle=, check_every=} -> reason, stats", "steps until the steady state, tmax, max_steps, a stop criterion, a signal or a divergence; reason is steady, tmax, steps, stopped, interrupted or diverged" },
  ["s:relax"] = { "s:relax{ftol=1e-6, max_iter=1e6} -> reason, {steps=, force_evals=, wall_s=, fmax=}", "FIRE 2.0 minimisation of the forces at fixed K and pressure" },
  ["s:numerics"] = { "s:numerics([{rtol=, atol=, hmax=, locate=, event_tol=, samples=, chatter_dt=}]) -> settings and counters", "sets the adaptive methods' and event location's settings; without a table returns them with the counters" },
  ["s:mark_velocity_full"] = { "s:mark_velocity_full()", "declares that s.v is v(t), not the paper's v(t - dt/2): use it at rest, before a jump" },
  ["s:stable_dt"] = { "s:stable_dt() -> dt", "the linearised stability limit of the paper's scheme, from the stiffest spring" },
  ["s:time_reached"] = { "s:time_reached(t [, now]) -> boolean", "whether the run has reached time t (at s.t, or at now) as its triggers count it, within a sum of steps' rounding" },
  ["s:set_budget"] = { "s:set_budget(n)", "an instruction budget per callback (0 to 2^31-1; 0: none), so a runaway callback stops with a clear error" },
  -- observables
  ["s:area"] = { "s:area() -> A", "the area of the network" },
  ["s:volume"] = { "s:volume() -> V", "the enclosed volume" },
  ["s:aspect"] = { "s:aspect() -> D/2R", "the aspect ratio: pole distance over the equatorial diameter" },
  ["s:pole_distance"] = { "s:pole_distance() -> D", "the distance between the poles" },
  ["s:equatorial_radius"] = { "s:equatorial_radius() -> R", "the mean axis distance of the middle ring(s)" },
  ["s:fraction"] = { "s:fraction(\"lat\"|\"long\") -> f", "the fraction of springs of that kind whose K differs from K0" },
  ["s:fractions"] = { "s:fractions() -> f_lat, f_long", "both fractions of excited springs" },
  ["s:spectrum"] = { "s:spectrum(\"long\" [, meridian] | \"lat\" [, k]) -> list", "the curvatures of one great half-circle (long) or one spring per ring (lat), south to north" },
  ["s:max_speed"] = { "s:max_speed() -> v", "the largest vertex speed" },
  ["s:shape_speed"] = { "s:shape_speed() -> v", "the largest vertex speed with the centre-of-mass motion and rigid rotation removed (the steady test's)" },
  ["s:drift"] = { "s:drift() -> speed, vx, vy, vz", "the centre-of-mass velocity" },
  ["s:net_force"] = { "s:net_force() -> abs(F), Fx, Fy, Fz", "the sum of all vertex forces" },
  ["s:kinetic_energy"] = { "s:kinetic_energy() -> E", "the kinetic energy" },
  ["s:spring_energy"] = { "s:spring_energy() -> E", "the elastic energy of the springs" },
  ["s:max_force"] = { "s:max_force() -> F", "the largest vertex force" },
  ["s:asymmetry"] = { "s:asymmetry() -> a", "the largest relative spread of a ring's radii, (max - min)/mean" },
  ["s:position"] = { "s:position(i) -> x, y, z", "the position of vertex i" },
  ["s:observe"] = { "s:observe() -> {t, p, A, V, AR, D, R_eq, f_lat, f_long, asym, vmax, KE, drift}", "the observables the result line and the CSVs report, in one table" },
  ["s:hash"] = { "s:hash() -> 16 hex digits", "FNV-1a over positions, velocities, K and t: the same script gives the same bits" },
  ["s:switch_counts"] = { "s:switch_counts() -> list", "the K changes of each spring (nil until the numerics exist)" },
  ["s:chatter"] = { "s:chatter() -> {{spring=, switches=, fast=}, ...}", "the springs that switched again within chatter_dt" },
  ["s:stop_at"] = { "s:stop_at(t [, name=\"stop_at\"])", "from a callback: the run in progress ends at the first step that reaches t, where tmax would end it (before that step's hooks), stopped_by name; math.huge cancels" },
  ["s:is_steady"] = { "s:is_steady{vtol=, settle=} -> boolean", "whether the state now passes the run's steady test (the shell's vtol and settle unless given); not from a callback" },
  ["s:stats"] = { "s:stats() -> {force_evals=, steps=, switches=, callbacks={...}}", "the counters, and each hook and watch with its calls, seconds and crossings" },
  ["s:stability"] = { "s:stability{method=\"auto\", tol=1e-3, sym_tol=1e-9, vector=true} -> {max_rate=, mode=, modes=, marginal=, vector=, ...}", "the linear stability spectrum of the state with K frozen (docs/stability.md)" },
  ["s:nudge"] = { "s:nudge(field, amplitude)", "moves every vertex by amplitude times field (a list of {x, y, z}, such as a stability mode)" },
  -- callbacks
  ["s:on"] = { "s:on(\"before_force\"|\"after_step\", fn [, {every=, period=, at=, after=, before=, when=, all=, any=, never=, name=, needs=}]) -> id", "a hook: fn(s) at each firing step; returning true stops the run (stopped)" },
  ["s:watch"] = { "s:watch{threshold=, fn=, quantity=\"curvature\", initial=true, every=, period=, name=} -> id", "calls fn(s, ids, dirs, initial) with the springs whose quantity crossed threshold this step" },
  ["s:remove"] = { "s:remove(id)", "removes a hook or watch; a stale or removed id is refused" },
  ["s:pending_hooks"] = { "s:pending_hooks() -> n | nil", "the hook states a loaded checkpoint holds, waiting for the hooks installed again" },
  ["s:restore_watches"] = { "s:restore_watches() -> n | nil, why", "applies a loaded shell's watch states to the watches installed now" },
  -- state
  ["s:clone"] = { "s:clone() -> s2", "an independent copy of the shell" },
  ["s:reset_K"] = { "s:reset_K()", "sets every spring's K back to K0" },
  ["s:save"] = { "s:save(path [, extra])", "saves the shell (positions, velocities, K, time, pressure, watch and hook states); shell.load reads it" },
  ["s:export"] = { "s:export(path)", "writes the state as NPZ, for numpy's np.load (docs/outputs.md)" },
  ["s:write_vtk"] = { "s:write_vtk(path [, {faces=, format=\"binary\", NAME = field}]) -> springs file, faces file", "the springs and faces as VTK PolyData for ParaView" },
  ["s:snapshot"] = "= shell.plot.snapshot",
  ["s:show"] = { "s:show([path]) -> path", "draws the shell (a PNG) and opens it when there is a display; always prints the path" },
  ["s:plot"] = "= shell.plot.plot_method",
  -- rules
  ["shell.models.model1"] = { "shell.models.model1{chi_c=0.05, K_low=0.05} -> rule", "the paper's model 1: a spring below chi_c softens to K_low, irreversibly; rule:install(s)" },
  ["shell.models.model2"] = { "shell.models.model2{chi_c=0.05, K_low=0.05, band=0} -> rule", "model 2: softened below chi_c, back to K0 above; rule:install(s)" },
  ["shell.models.model3"] = { "shell.models.model3{chi_c=0.05, K_low=0.2, K_high=5, band=0} -> rule", "model 3: K_low below chi_c, K_high above; rule:install(s)" },
  ["shell.models.threshold"] = { "shell.models.threshold{chi_c=0.05, below=0.05, above=nil, reversible=true, band=0, quantity=\"curvature\", name=\"threshold\"} -> rule", "the general two-state rule the models are made of" },
  ["shell.models.none"] = { "shell.models.none() -> rule", "a rule that does nothing" },
  -- protocols
  ["shell.protocol.constant"] = { "shell.protocol.constant(p) -> protocol", "p from now on; protocol:install(s)" },
  ["shell.protocol.step"] = { "shell.protocol.step(t, p) -> protocol", "the pressure steps to p at time t; protocol:install(s)" },
  ["shell.protocol.ramp"] = { "shell.protocol.ramp{t0=, t1=, p0=, p1=, every=} -> protocol", "linear from p0 at t0 to p1 at t1, constant outside; protocol:install(s)" },
  ["shell.protocol.table"] = { "shell.protocol.table({{t, p}, ...} [, {every=}]) -> protocol", "piecewise linear through the points (two at one time: a jump); protocol:install(s)" },
  ["shell.protocol.fn"] = { "shell.protocol.fn(function(s) return p end [, {every=, needs=}]) -> protocol", "any function of the state; protocol:install(s)" },
  ["shell.protocol.resumed"] = { "shell.protocol.resumed(s, t_prev)", "s continues from a checkpoint whose last step began at t_prev: a step reached then does not fire again" },
  ["shell.protocol.staircase"] = { "shell.protocol.staircase{ps={...} | from=, to=, step= [, back=true], hold=, levels=PATH, on_level=fn(row, s)} -> staircase", "quasi-static levels of p, each held until the shell is steady (or for hold); st:install(s), st:levels(), st:write(path); under paper.run it saves and resumes" },
  ["shell.protocol.run"] = { "shell.protocol.run(s, {tmax=, vtol=, settle=, steady_now=}) -> reason, stats", "runs s as paper.run does: held to a protocol's last change of p, a staircase moved on level by level" },
  ["shell.protocol.drive"] = { "shell.protocol.drive(s, obj)", "registers obj (with :deadline, :due, :advance, :state, :restore) to be moved on by protocol.run between runs" },
  ["shell.protocol.undrive"] = { "shell.protocol.undrive(s, obj)", "takes obj off protocol.run's registry for s" },
  ["shell.protocol.running"] = { "shell.protocol.running(s) -> boolean", "whether protocol.run runs s now" },
  ["shell.protocol.steady_due"] = { "shell.protocol.steady_due(s) -> boolean", "whether s is on a step the run tested for steady now (a checkpoint saved there records it)" },
  ["shell.protocol.describe"] = { "shell.protocol.describe(s) -> string | nil", "the staircases' levels in words (level 3/9 p=0.07), the progress line's label" },
  ["shell.protocol.outputs"] = { "shell.protocol.outputs(s) -> {{what, path}, ...}", "the files the protocols driven on s write (a staircase's levels=), for util.distinct" },
  ["shell.protocol.states"] = { "shell.protocol.states(s) -> table", "the driven protocols' states, as paper.run saves them with a checkpoint" },
  ["shell.protocol.restore"] = { "shell.protocol.restore(s, saved) -> true | nil, why", "gives the driven protocols their saved states back (nil and the reason on a mismatch)" },
  ["shell.protocol.last_event"] = { "shell.protocol.last_event(s) -> t | nil", "the latest time at which a protocol installed on s still changes p" },
  -- stop criteria
  ["shell.stop.when"] = { "shell.stop.when([s,] pred [, every=100 [, name=\"stop\"]]) -> criterion", "stops the run (stopped, stopped_by=name) when pred(s) is true; with s first installed at once, else crit:install(s)" },
  ["shell.stop.stationary"] = { "shell.stop.stationary{window=50, wtol=1e-4, name=\"stationary\", switches=} -> criterion", "stops a chattering run (springs still switching) once the means of A and D/2R over three windows agree to wtol; crit:install(s), crit.result holds the last window's means and chatter (the model scripts' window=)" },
  ["shell.stop.area_outside"] = { "shell.stop.area_outside([s,] lo, hi [, every]) -> criterion", "stops the run when the area leaves [lo, hi]; with s first installed at once" },
  -- output
  ["shell.output.csv"] = { "shell.output.csv(path, {{name, meaning [, unit]}, ...} [, {note=, keep=}]) -> rec", "a CSV recorder: rec:row(t), rec:flush(), rec:close() (written to PATH.tmp, renamed on close)" },
  ["shell.output.record"] = { "shell.output.record(s, path [, period=0.1]) -> rec", "records s:observe() into a CSV every period; rec:close() after the run" },
  ["shell.output.result"] = { "shell.output.result(fields) | shell.output.result(s [, o]) -> line [, fields]", "prints the one result line (the first eleven fields in order, the rest sorted); with a shell, state_fields(s, o)'s" },
  ["shell.output.state_fields"] = { "shell.output.state_fields(s [, {status=, stats=, model=, p=, dt=, wall_s=}]) -> fields", "the result line's fields for the state of s, as shell.paper.run prints them" },
  ["shell.output.result_word"] = { "shell.output.result_word(text) -> word", "text as one word of the result line (a space, =, % or a control character as %XX)" },
  ["shell.output.write_rows"] = { "shell.output.write_rows(path, rows [, columns])", "a CSV of tables, one row each (columns: names or {name, meaning [, unit]})" },
  ["shell.output.unlike_record"] = { "shell.output.unlike_record(text, {bytes=, fnv=}) -> nil | why", "whether text begins with the bytes a recorder's rec:sync() recorded" },
  -- the paper's protocol
  ["shell.paper.run"] = { "shell.paper.run(name, rule, args [, setup]) -> s, fields", "the paper's protocol end to end: prepare at p0, switch the rule on at t_on, run to the steady state, print the result line" },
  ["shell.paper.prepare"] = { "shell.paper.prepare{dt=, p0=, t_on=, integrator=, prep=} -> s, reason, stats", "the ground state swollen at p0 until t_on (prep= caches it in a file)" },
  ["shell.paper.args"] = { "shell.paper.args([extra [, list]]) -> a", "the parsed arguments of a model script: the standard ones (p=, dt=, ...) and extra's" },
  ["shell.paper.spec"] = { "shell.paper.spec([extra]) -> spec", "a copy of shell.paper.arg_spec with extra's entries added or replaced" },
  ["shell.paper.check"] = { "shell.paper.check(a)", "validates parsed model arguments (a tmax before t_on, a dt longer than the run, ...)" },
  ["shell.paper.first_mark"] = { "shell.paper.first_mark(s, period [, origin=0]) -> t", "the first time origin + k period that s has not reached (a landed adaptive state: at s.landing_step_end): a resumed period= hook's t0" },
  ["shell.paper.add_stability"] = { "shell.paper.add_stability(s, fields) -> spectrum", "adds the end state's max_rate, mode and marginal to a result line's fields" },
  ["shell.paper.verbosity"] = { "shell.paper.verbosity(a) -> 0 | 1 | 2", "the verbosity: a.verbosity, else the program's -q / -v" },
  -- checkpoints
  ["shell.checkpoint.save"] = { "shell.checkpoint.save(s, path [, {rule, ...}])", "the shell and each object's :state() in one file" },
  ["shell.checkpoint.load"] = { "shell.checkpoint.load(path [, {rule, ...} [, {watches=false}]]) -> s, states", "loads a shell, installs the objects on it and restores their states" },
  ["shell.checkpoint.every"] = { "shell.checkpoint.every(s, n, path [, {rule, ...}]) -> id, handle", "saves now and after every n-th step; handle:remove() stops it" },
  ["shell.checkpoint.load_file"] = { "shell.load(path) -> s, extra", "loads a shell s:save wrote (a FIFO or a device refused before it is opened)" },
  ["shell.checkpoint.save_file"] = "= s:save",
  ["shell.checkpoint.encode"] = { "shell.checkpoint.encode(v) -> string", "booleans, numbers (exactly), strings and tables of them, as data (never code)" },
  ["shell.checkpoint.decode"] = { "shell.checkpoint.decode(string) -> v", "the inverse of encode; malformed data is an error" },
  ["shell.checkpoint.unsaveable"] = { "shell.checkpoint.unsaveable(v, where [, depth [, inside]]) -> nil | why", "whether encode could keep v, else why not, naming it from where" },
  -- sweeps and bisection
  ["shell.sweep.run"] = { "shell.sweep.run{script=, args=, grid=|points=, workers=, dir=, shared_file=, allow_failures=, out=} -> rows, seconds", "runs a script once per point on all cores and collects their result lines" },
  ["shell.sweep.range"] = { "shell.sweep.range(a, b, h) -> list", "the numbers from a to b by h, inclusive" },
  ["shell.sweep.expand"] = { "shell.sweep.expand(grid) -> points", "every combination of the grid's values" },
  ["shell.sweep.jobs"] = { "shell.sweep.jobs{script=, args=, grid=|points=, dir=} -> commands", "one self-contained command per point (GNU parallel, SLURM arrays)" },
  ["shell.sweep.write_jobs"] = { "shell.sweep.write_jobs(o, path)", "writes the job list, one command per line" },
  ["shell.sweep.merge"] = { "shell.sweep.merge{script=, grid=|points=, dir=, out=} -> rows", "collects the points' result lines into rows" },
  ["shell.sweep.columns"] = { "shell.sweep.columns(rows, points) -> names", "a sweep's CSV columns: the swept parameters, the result line's fields in order, the rest sorted" },
  ["shell.sweep.write_csv"] = { "shell.sweep.write_csv(path, rows [, columns])", "writes a sweep's rows as a CSV" },
  ["shell.sweep.failed_message"] = { "shell.sweep.failed_message(rows) -> nil | line", "the line naming the points that failed after printing their result" },
  ["shell.sweep.parse_result"] = "= shell.util.parse_result",
  ["shell.bisect.locate"] = { "shell.bisect.locate{eval=, lo=, hi=, tol=1e-5, per_round=2, keys=, rlo=, rhi=, log=, settled=, min_other=} -> r", "locates a discontinuity of the steady state in a parameter (a critical pressure)" },
  ["shell.bisect.sweep_eval"] = { "shell.bisect.sweep_eval{script=, args=, workers=, param=\"p\", dir=, shared_file=} -> eval", "an eval for locate that runs a script once per point" },
  ["shell.bisect.jumps"] = { "shell.bisect.jumps(rows [, {param=, min=}]) -> brackets", "the brackets between consecutive rows, largest jump first" },
  ["shell.bisect.distance"] = { "shell.bisect.distance(r1, r2 [, keys]) -> d, key", "the jump between two rows" },
  ["shell.bisect.settled"] = { "shell.bisect.settled(row) -> boolean", "whether the row's run ended in a steady state" },
  ["shell.bisect.format"] = { "shell.bisect.format(r) -> line", "locate's answer in one line" },
  -- pictures
  ["shell.plot.series"] = { "shell.plot.series{data=|csv=, x=\"t\", y=, y2=, by=, by_style=, colors=, key=, out=, title=, xlabel=, ylabel=, y2label=, logy=, svg=, size=, with=} -> files", "plots columns of a series against x (y2 on the right axis; by= one curve per value)" },
  ["shell.plot.plot_method"] = { "s:plot{y=, ...} -> files", "plot.series of the last plot.recorder of s (or data=, csv=)" },
  ["shell.plot.snapshot"] = { "s:snapshot(path [, {svg=, title=, marks=, elev=, az=, size=, range=, triangulation=, label=, back=, key=}]) -> files", "a 3D wireframe of the shell, springs coloured by state" },
  ["shell.plot.recorder"] = { "shell.plot.recorder(s [, {period=1}]) -> series", "keeps s:observe() in memory for s:plot; series:stop()" },
  ["shell.plot.read_csv"] = { "shell.plot.read_csv(path) -> series", "reads a CSV into columns" },
  ["shell.plot.write_csv"] = { "shell.plot.write_csv(path, columns, names)", "writes columns[name][i] as a CSV" },
  ["shell.plot.capture"] = { "shell.plot.capture(s [, extra]) -> frame", "the shell now as a frame (positions, spring states) for movies" },
  ["shell.plot.record_frames"] = { "shell.plot.record_frames(s, path, period) -> writer", "records a frame every period into a frames file; writer:close() after the run" },
  ["shell.plot.frame_writer"] = { "shell.plot.frame_writer(path, s) -> writer", "a frames file to add frames to (writer:add(frame), writer:close())" },
  ["shell.plot.read_frames"] = { "shell.plot.read_frames(path) -> frames", "reads a frames file back" },
  ["shell.plot.movie"] = { "shell.plot.movie(frames, dir [, o]) -> {frames=, gif=, mp4=, message=}", "draws the frames as PNGs and joins them into a GIF (and an MP4 with ffmpeg)" },
  ["shell.plot.shape"] = { "shell.plot.shape(frame_or_shell, out [, o]) -> files", "one wireframe picture" },
  ["shell.plot.wire"] = { "shell.plot.wire(frame, datafile [, o]) -> commands", "one panel's gnuplot commands (options: plot.wire_options)" },
  ["shell.plot.wire_part"] = { "shell.plot.wire_part(o) -> o2", "the wireframe's own options of a picture's options" },
  ["shell.plot.figure"] = { "shell.plot.figure(out, body [, {svg=, size=}]) -> files", "draws gnuplot commands into a PNG (and an SVG)" },
  ["shell.plot.bounds"] = { "shell.plot.bounds(frames [, o]) -> {umin=, umax=, vmin=, vmax=}", "the picture range that holds every frame" },
  ["shell.plot.available"] = { "shell.plot.available() -> boolean", "whether gnuplot is installed" },
  ["shell.plot.topology"] = { "shell.plot.topology(s) -> topo", "the network's vertex and spring ids, for pictures" },
  ["shell.plot.topology_of"] = { "shell.plot.topology_of(ntheta, nphi) -> topo", "the topology of a default-shaped globe of that size" },
  ["shell.plot.run"] = { "shell.plot.run(script)", "runs a gnuplot script; an error carries gnuplot's message" },
  ["shell.plot.output"] = { "shell.plot.output(path) -> {name=, publish(), abort()}", "a picture written to path.tmp and renamed when complete" },
  ["shell.plot.quote"] = { "shell.plot.quote(text) -> string", "text as a gnuplot string (a backquote cannot run a command)" },
  ["shell.plot.install"] = { "shell.plot.install(methods)", "adds s:snapshot and s:plot to the methods table" },
  -- VTK and progress
  ["shell.vtk.series"] = { "shell.vtk.series(s, prefix [, period=1 | trigger [, {format=, faces=}]]) -> series", "a VTK snapshot now and every period, with prefix.pvd for ParaView" },
  ["shell.vtk.write_pvd"] = { "shell.vtk.write_pvd(path, {{t=, file= [, part=]}, ...})", "writes a ParaView series file" },
  ["shell.progress.install"] = { "shell.progress.install(s, {tmax=, vtol=, label=, interval=0.5, check=25, every=, stream=, force=, width=}) -> progress", "a progress line on stderr (on a terminal); progress:done()" },
  ["shell.progress.auto"] = { "shell.progress.auto(s, tmax, vtol) -> nil | {close=}", "the progress line every run shows on a terminal (core.on_run's observer)" },
  ["shell.progress.wrap"] = { "shell.progress.wrap()", "puts progress.auto back as the runs' observer" },
  ["shell.progress.duration"] = { "shell.progress.duration(seconds) -> text", "a duration as 45s, 12m05s or 3h20m" },
  -- util
  ["shell.util.error"] = { "shell.util.error(message [, fields])", "raises the library's error object (exit 1; fields such as path= kept)" },
  ["shell.util.usage"] = { "shell.util.usage(message [, fields])", "raises a usage error (exit 2)" },
  ["shell.util.misuse"] = { "shell.util.misuse(fmt, ...)", "raises a usage error at the script's line (file:line: message)" },
  ["shell.util.is_error"] = { "shell.util.is_error(e) -> boolean", "whether e is the library's error object" },
  ["shell.util.is_interrupt"] = { "shell.util.is_interrupt(e) -> boolean", "whether e is the stop a second signal raises" },
  ["shell.util.passed_on"] = { "shell.util.passed_on(pcall(...)) -> ok, ...", "pcall's results, the stop of a second signal raised again" },
  ["shell.util.tidy"] = { "shell.util.tidy(f, ...) -> nil | stop", "f(...) as a cleanup whose failure does not matter, a signal's stop returned" },
  ["shell.util.interrupted"] = { "shell.util.interrupted() -> boolean", "whether the program has received SIGINT or SIGTERM" },
  ["shell.util.reason"] = { "shell.util.reason(err) -> text", "an error's message without its file:line" },
  ["shell.util.where"] = { "shell.util.where() -> \"file:line: \"", "the innermost line of the script on the stack" },
  ["shell.util.source_name"] = { "shell.util.source_name(info) -> name", "the chunk's name of a debug.getinfo table" },
  ["shell.util.describe"] = { "shell.util.describe(v) -> text", "a value for a message: its type, and a scalar's value" },
  ["shell.util.check"] = { "shell.util.check(fname, what, v, kind) -> v", "a usage error at the script's line when v is not of kind (\"number\", \"string?\", ...)" },
  ["shell.util.colon"] = { "shell.util.colon(method, self [, obj])", "refuses obj.method() written for obj:method()" },
  ["shell.util.options"] = { "shell.util.options(fname, o, spec) -> o", "checks the options spec names, by kind" },
  ["shell.util.strict_options"] = { "shell.util.strict_options(fname, o, spec, ...) -> o", "options checked by kind, an unknown one refused with the nearest" },
  ["shell.util.nearest"] = { "shell.util.nearest(name, names) -> name | nil", "the name of names a slip of the keyboard away (did you mean)" },
  ["shell.util.quote"] = { "shell.util.quote(text) -> word", "text as one POSIX shell word" },
  ["shell.util.command"] = { "shell.util.command{argv...} -> line", "a command line with every word quoted" },
  ["shell.util.execute"] = { "shell.util.execute(cmd) -> ok, output, how, code", "runs a command line, its stderr joined to its output" },
  ["shell.util.has_command"] = { "shell.util.has_command(name) -> boolean", "whether a program is on PATH" },
  ["shell.util.check_path"] = { "shell.util.check_path(path [, what]) -> path", "a non-empty name without a NUL byte" },
  ["shell.util.check_input"] = { "shell.util.check_input(path [, what]) -> path", "an existing readable regular file (a FIFO or device refused unopened)" },
  ["shell.util.check_output"] = { "shell.util.check_output(path [, what]) -> kind", "refuses before any work a name the atomic writer could not publish" },
  ["shell.util.distinct"] = { "shell.util.distinct{{what, path}, ...}", "refuses one file named for two outputs (or an output and an input)" },
  ["shell.util.kind"] = { "shell.util.kind(path) -> \"file\" | \"directory\" | ... | nil", "what is at path, asked of stat(2)" },
  ["shell.util.kinds"] = { "shell.util.kinds(a [, b]) -> kind of a, kind of b", "util.kind of one or two paths at once" },
  ["shell.util.exists"] = { "shell.util.exists(path) -> boolean", "whether anything is at path" },
  ["shell.util.is_file"] = { "shell.util.is_file(path) -> boolean", "whether path is a regular file" },
  ["shell.util.is_dir"] = { "shell.util.is_dir(path) -> boolean", "whether path is a folder" },
  ["shell.util.dirname"] = { "shell.util.dirname(path) -> folder", "the folder holding path (\".\" for a bare name)" },
  ["shell.util.mkdir_p"] = { "shell.util.mkdir_p(dir)", "makes dir and its parents, as mkdir -p" },
  ["shell.util.hold"] = { "shell.util.hold(path [, what]) -> lock", "holds PATH.lock so no other program writes path; lock:close()" },
  ["shell.util.temp_dir"] = { "shell.util.temp_dir() -> {path=, keep()}", "a new folder under $TMPDIR, removed when its scope ends unless kept" },
  ["shell.util.temp_file"] = { "shell.util.temp_file([suffix]) -> {path=, keep(), remove()}", "a new empty file under $TMPDIR, removed when its scope ends unless kept" },
  ["shell.util.stale_temp_dirs"] = { "shell.util.stale_temp_dirs() -> list", "the temporary folders a program now gone left under $TMPDIR" },
  ["shell.util.open"] = { "shell.util.open(path [, {sync=, temp=, keep=, what=}]) -> writer", "writes PATH.tmp, every write checked, renamed by writer:close()" },
  ["shell.util.is_writer"] = { "shell.util.is_writer(v) -> boolean", "whether v is a writer of util.open" },
  ["shell.util.write_file"] = { "shell.util.write_file(path, text [, o])", "the whole file at once, atomically" },
  ["shell.util.read_file"] = { "shell.util.read_file(path [, what]) -> text", "a regular file's contents" },
  ["shell.util.exact_number"] = { "shell.util.exact_number(v) -> text", "v in 12 digits where they read back as v, else 17" },
  ["shell.util.full"] = { "shell.util.full(v) -> text", "a value written so that it reads back exactly" },
  ["shell.util.result_line"] = { "shell.util.result_line(fields [, {format=, order=}]) -> line", "the result line's text: the first eleven fields in order, the rest sorted" },
  ["shell.util.parse_result"] = { "shell.util.parse_result(line) -> fields | nil", "reads a result line back into a table, numbers converted" },
  ["shell.util.printable"] = { "shell.util.printable(text) -> text", "control characters escaped, for a one-line message" },
  ["shell.util.csv_field"] = { "shell.util.csv_field(text) -> field", "text as one CSV field, quoted where needed" },
  ["shell.util.csv_rows"] = { "shell.util.csv_rows(text) -> records", "the records of a CSV text (quoted fields may hold commas and line breaks)" },
  ["shell.util.csv_split"] = { "shell.util.csv_split(line) -> fields", "the fields of one CSV line" },
  -- this
  ["shell.help"] = { "help | help(f) | help(\"s:run\") | help(shell.output) | help(s)", "how to begin; a function's signature and meaning; a module's or a shell's list" },
}

-- the short screen of `help` alone
H.screen = [[
activeshell, active elastic shells in Lua 5.4 (a line is a chunk: no `local`)
  s = shell.globe{}                  a shell: the ground-state sphere
  s.pressure = 0.1; s.dt = 1e-2      its fields: t, pressure, dt, integrator...
  shell.models.model1{}:install(s)   a rule (model1, model2, model3, threshold)
  s:step(100); s:run{tmax = 500}     step; run to the steady state or tmax
                                     (Ctrl-C stops a run, the state kept)
  s:area(), s:aspect(), s:observe()  observe: A, D/2R, all observables at once
  s.K, s.curvature, s.x              views: springs' K and curvature, positions
  s:on("after_step", fn, {every=10}) a hook; s:watch{threshold=, fn=} a watch
  s:show(), s:snapshot("shape.png")  a picture; s:write_vtk("s.vtp"): ParaView
  s:save("s.ckpt"); shell.load(...)  save, and come back
  help(s.run), help("s:watch")       a method's signature and meaning
  help(s), help(shell.output)        a shell's methods, a module's functions
  Ctrl-D or os.exit()                quit
Reference: docs/lua-api.md; tutorial: docs/models.md; man activeshell]]

-- The library's modules, as help lists them (shell.X tables of functions)
local function modules()
  local shell = require "activeshell"
  local list = {}
  for k, v in pairs(shell) do
    if type(v) == "table" and k ~= "methods" and k ~= "help" then list[#list + 1] = k end
  end
  table.sort(list)
  return list
end

-- Every public name the library has, with its function: "s:m" for the
-- shell's methods, "shell.x" and "shell.m.x" for the library's functions
-- (what tests/test_help.lua holds the entries to).
function H.names()
  local shell = require "activeshell"
  local names = {}
  for k, v in pairs(shell.methods) do
    if type(k) == "string" and type(v) == "function" then names["s:" .. k] = v end
  end
  for k, v in pairs(shell) do
    if type(v) == "function" then names["shell." .. k] = v end
  end
  names["shell.args"] = shell.args
  for _, m in ipairs(modules()) do
    for k, v in pairs(shell[m]) do
      if type(k) == "string" and type(v) == "function" then names["shell." .. m .. "." .. k] = v end
    end
  end
  return names
end

-- the entry of a name, and the name it was found under ("= name" followed)
local function entry(name)
  local e = H.entries[name]
  if type(e) == "string" then return H.entries[e:sub(3)], e:sub(3) end
  return e, name
end

local function line(e) return e[1] .. "\n    " .. e[2] end

-- the names a function has (an alias's too), entries first
local function names_of(f)
  local found = {}
  for name, g in pairs(H.names()) do if g == f then found[#found + 1] = name end end
  table.sort(found, function(a, b)
    local ea, eb = type(H.entries[a]) == "table", type(H.entries[b]) == "table"
    if ea ~= eb then return ea end
    return a < b
  end)
  return found
end

local function listing(title, prefix)
  local out, keys = { title }, {}
  for name, e in pairs(H.entries) do
    if name:sub(1, #prefix) == prefix and not name:sub(#prefix + 1):find("[.:]") then keys[#keys + 1] = name end
  end
  table.sort(keys)
  for _, name in ipairs(keys) do
    local e = entry(name)
    local what = #e[2] > 76 and (e[2]:sub(1, 73):gsub("%s*%S*$", "") .. " ...") or e[2] -- (one line each)
    out[#out + 1] = ("  %s\n      %s"):format(e[1]:match("^[^%s({]+") or name, what)
  end
  return table.concat(out, "\n")
end

-- H.text(x) -> the help text of x (nil: the screen)
function H.text(x)
  local shell = require "activeshell"
  if x == nil or x == H then return H.screen end
  if getmetatable(x) == "activeshell.shell" then return listing("a shell's methods (help(s.name) for one):", "s:") end
  if type(x) == "function" then
    local names = names_of(x)
    local e, name = entry(names[1] or "")
    if not e then
      util.misuse("help: this function is none of the library's (help lists shell.* and the shell's methods)")
    end
    local also = {} -- (the other names, but the one the signature shows)
    for _, n in ipairs(names) do
      local shown = e[1]:sub(1, #n + 1)
      if shown ~= n .. "(" and shown ~= n .. "{" then also[#also + 1] = n end
    end
    return line(e) .. (#also > 0 and ("\n    (also " .. table.concat(also, ", ") .. ")") or "")
  end
  if type(x) == "table" then
    if x == shell then
      return "the library's modules (help(shell.NAME) lists one): " .. table.concat(modules(), ", ")
    end
    for _, m in ipairs(modules()) do
      if shell[m] == x then return listing(("shell.%s (help(shell.%s.NAME) for one):"):format(m, m), "shell." .. m .. ".") end
    end
    util.misuse("help: this table is none of the library's modules (try help(shell) for their names)")
  end
  if type(x) == "string" then
    local name = x:gsub("^s%.", "s:")
    if not H.entries[name] and not name:find("^s:") and not name:find("^shell%.") then
      name = H.entries["s:" .. name] and ("s:" .. name) or ("shell." .. name)
    end
    local e, found = entry(name)
    if e then return line(e) .. (found ~= name and ("\n    (" .. name .. " is " .. found .. ")") or "") end
    local keys = {}
    for k in pairs(H.entries) do keys[#keys + 1] = k end
    local near = util.nearest(name, keys)
    util.misuse("help: no entry for '%s'%s (help(shell) lists the modules, help(s) a shell's methods)",
      util.printable(x), near and (" (did you mean '%s'?)"):format(near) or "")
  end
  util.misuse("help: give a library function, a shell method, a module, a shell or a name such as \"s:run\" (got %s)",
    util.describe(x))
end

-- help(x) prints H.text(x); `help` alone, echoed, is the screen
return setmetatable(H, {
  __call = function(_, ...)
    if select("#", ...) > 1 then util.misuse("help: one thing at a time (got %d arguments)", select("#", ...)) end
    print(H.text(...))
  end,
  __tostring = function() return H.screen end,
})
