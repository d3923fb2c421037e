test_inc = include_directories('common')

# ---- unit tests: one executable per core module ---------------------------
unit_tests = {
  'boxspline': files('unit/test_boxspline.c'),
  'quadrature': files('unit/test_quadrature.c'),
  'assembly': files('unit/test_assembly.c'),
  'constraints': files('unit/test_constraints.c'),
  'mesh': files('unit/test_mesh.c'),
  'stability': files('unit/test_stability.c'),
  'deflation': files('unit/test_deflation.c'),
  'writers': files('unit/test_writers.c'),
  'refine': files('unit/test_refine.c'),
}
foreach name, src : unit_tests
  exe = executable('test_' + name, src,
    include_directories: test_inc,
    dependencies: [lcem_core_dep])
  test('unit/' + name, exe, suite: 'unit', timeout: 300)
endforeach

# the multigrid preconditioner (core/mg) on real scenes: needs the energy plugins
test('unit/mg', executable('test_mg', files('unit/test_mg.c'), include_directories: test_inc,
  dependencies: [lcem_core_dep]), depends: all_plugins, suite: 'unit', timeout: 300)

# ---- Loop subdivision elements on unstructured meshes (core/fem/loop)
loop_unit_tests = {
  'loop_trimesh': files('unit/test_loop_trimesh.c'),
  'loop_eval': files('unit/test_loop_eval.c'),
  'loop_meshgen': files('unit/test_loop_meshgen.c'),
  'loop_refine': files('unit/test_loop_refine.c'),
  'loop_msh': files('unit/test_loop_msh.c'),
  'loop_tables': files('unit/test_loop_tables.c'),
  'loop_bc': files('unit/test_loop_bc.c'),
  'loop_convergence': files('unit/test_loop_convergence.c'),
  'loop_assembly': files('unit/test_loop_assembly.c'),
  'loop_levels': files('unit/test_loop_levels.c'),
  'loop_weak': files('unit/test_loop_weak.c'),
}
foreach name, src : loop_unit_tests
  test('unit/' + name, executable('test_' + name, src, include_directories: test_inc,
    dependencies: [lcem_core_dep]), suite: 'unit', timeout: 300)
endforeach
# the measurements of docs/loop.md (tools/make_docs_loop.sh)
bench_loop = executable('bench_loop', files('bench/bench_loop.c'), dependencies: [lcem_core_dep])
# meshes from the installed gmsh, if any (the test exits 77 = skipped without it)
gmsh_prog = find_program('gmsh', required: false)
test('unit/loop_gmsh', executable('test_loop_gmsh', files('unit/test_loop_gmsh.c'), include_directories: test_inc,
  dependencies: [lcem_core_dep]),
  args: [gmsh_prog.found() ? gmsh_prog.full_path() : '', meson.current_source_dir() / 'inputs' / 'msh'],
  suite: 'unit', timeout: 300)

test('unit/json', executable('test_json', files('unit/test_json.c'), include_directories: test_inc,
  dependencies: [lcem_core_dep]), suite: 'unit')

test_lua_params = executable('test_lua_params', files('unit/test_lua_params.c', '../core/lua/lua_params.c'),
  include_directories: test_inc, dependencies: [lcem_core_dep, lua_dep])
test('unit/lua_params', test_lua_params, suite: 'unit')

subdir('inputs/plugins')
test_plugin_loader = executable('test_plugin_loader', files('unit/test_plugin_loader.c'),
  include_directories: test_inc, dependencies: [lcem_core_dep])
test('unit/plugin_loader', test_plugin_loader, args: [meson.current_build_dir() / 'inputs' / 'plugins'],
  depends: test_plugin_modules, suite: 'unit')

# ---- a stage from C: stress flag, clone, levels, events, restart, stop (the fire plugin)
test('unit/solve', executable('test_solve', files('unit/test_solve.c'), include_directories: test_inc,
  dependencies: [lcem_core_dep]), args: [build_plugin_dir, meson.current_build_dir()],
  depends: solver_plugins['fire'], suite: 'unit', timeout: 120)

# ---- the core's layers (docs/architecture.md): includes point down, Lua only in
# the binding and the CLI, the terminal only in the CLI
test('unit/layers', find_program('layers/check.sh'), args: [meson.project_source_root()], suite: 'unit',
  timeout: 120) # a few hundred greps: 2 s of CPU, but 30 s of wall time on a loaded machine

# ---- the private helpers of core/util (CHOLMOD's part only where it is built)
test('unit/util', executable('test_util', files('unit/test_util.c'), include_directories: test_inc,
  c_args: cholmod_dep.found() ? ['-DLCEM_HAVE_CHOLMOD'] : [],
  dependencies: [lcem_core_dep]), suite: 'unit')

# ---- every public header compiles on its own --------------------------------
foreach h : ['common', 'param', 'energy', 'solver', 'plugin', 'tensor2']
  src = configure_file(output: 'header_' + h + '.c',
    configuration: {'H': h},
    input: 'unit/header_alone.c.in')
  test('header/' + h, executable('header_' + h, src, include_directories: public_inc),
    suite: 'unit')
endforeach
# ... and so does every core/util header, without CHOLMOD's header or define
# (lcem_cholmod.h then declares nothing)
foreach h : ['lcem_clock', 'lcem_vec', 'lcem_csc', 'lcem_cholmod', 'lcem_status', 'lcem_levenshtein']
  src = configure_file(output: 'util_' + h + '.c',
    configuration: {'H': h},
    input: 'unit/util_alone.c.in')
  test('header/util-' + h, executable('util_' + h, src, include_directories: [public_inc, util_inc]),
    suite: 'unit')
endforeach

# ---- plugins: descriptor-driven kernel Taylor tests, backends on mock problems
test_kernels = executable('test_kernels', files('plugins/test_kernels.c'),
  include_directories: [test_inc, public_inc, util_inc], dependencies: [m_dep, dl_dep])
foreach name, mod : energy_plugins
  test('plugins/kernels-' + name, test_kernels, args: [mod.full_path()], depends: mod, suite: 'plugins')
endforeach
test_relaxed = executable('test_relaxed', files('plugins/test_relaxed.c'),
  include_directories: [test_inc, public_inc], dependencies: [m_dep, dl_dep])
test('plugins/relaxed', test_relaxed, args: [energy_plugins['relaxed'].full_path(),
  energy_plugins['unconstrained'].full_path()], depends: [energy_plugins['relaxed'],
  energy_plugins['unconstrained']], suite: 'plugins', timeout: 300)

# petsc: what MPI_Init keeps until exit is not a leak of ours (the file says
# why); every test that may load the petsc backend runs with these options
lsan_mpi = 'fast_unwind_on_malloc=0:suppressions=' + meson.current_source_dir() / 'plugins' / 'lsan_mpi_init.supp'
if import('fs').exists('plugins/test_backends.c')
  test_backends = executable('test_backends', files('plugins/test_backends.c'),
    include_directories: [test_inc, public_inc, util_inc], dependencies: [m_dep, dl_dep])
  foreach name, mod : solver_plugins
    lsan = name == 'petsc' ? {'LSAN_OPTIONS': lsan_mpi} : {}
    test('plugins/backend-' + name, test_backends, args: [mod.full_path()], depends: mod,
      env: lsan, suite: 'plugins', timeout: 300)
  endforeach
endif

# ---- bad input: every scenario in tests/inputs fails cleanly with its message
test('inputs/bad-scenarios', find_program('inputs/run_inputs.sh'),
  args: [lcem_exe.full_path(), meson.current_build_dir() / 'inputs' / 'plugins'],
  depends: [lcem_exe] + test_plugin_modules + all_plugins,
  suite: 'inputs', timeout: 300)

# ---- a user's energy term, built from one .c file against the installed headers
test('outoftree/plugin', find_program('outoftree/run.sh'),
  args: [meson.project_build_root(), meson.project_source_root()],
  depends: [lcem_exe] + all_plugins,
  suite: 'outoftree', timeout: 300)

# ---- benchmarks (meson test --benchmark, or run the executables): measure, never assert
bench_assembly = executable('bench_assembly', files('bench/bench_assembly.c'),
  dependencies: [lcem_core_dep])
benchmark('assembly', bench_assembly, args: ['400', '160', '3'], depends: all_plugins, timeout: 1800)
# the multigrid preconditioner on the Down-Up sheet (docs/multigrid.md, tools/make_docs_multigrid.sh)
bench_mg = executable('bench_mg', files('bench/bench_mg.c'), include_directories: test_inc,
  dependencies: [lcem_core_dep])
benchmark('multigrid', bench_mg, args: ['cells=100x40,200x80'], depends: all_plugins, timeout: 1800)
# assembled against matrix-free Hessian products (docs/multigrid.md, issue 21 point 3)
bench_hessfree = executable('bench_hessfree', files('bench/bench_hessfree.c'), include_directories: test_inc,
  dependencies: [lcem_core_dep])
benchmark('hessfree', bench_hessfree, args: ['cells=100x40,200x80'], depends: all_plugins, timeout: 1800)
# docs/benchmarks.md, the whole speed-against-error report (issues 8, 9; about 70 min):
#   ninja -C build bench-report     (options: BENCH_SET="--set sections=B ..." in the environment)
run_target('bench-report', command: [find_program('sh'), meson.project_source_root() / 'tools' / 'make_docs_benchmarks.sh',
  meson.project_build_root()], depends: [lcem_exe, bench_assembly] + all_plugins)

# ---- boundary data of the paper's scenarios, exact constraints, continuation
test('scenarios/boundary_data', lcem_exe, args: ['run', files('scenarios/boundary_data.lua'), '--quiet'],
  depends: all_plugins, suite: 'scenarios', timeout: 300)

# ---- scenarios: Lua scenarios asserting with error() (a failure exits non-zero)
test('scenarios/homogeneous', lcem_exe, args: ['run', files('scenarios/homogeneous.lua')],
  depends: all_plugins, suite: 'scenarios')
test('scenarios/cylinder', lcem_exe, args: ['run', files('scenarios/cylinder.lua')],
  depends: all_plugins, suite: 'scenarios')
test('scenarios/loop_bc', lcem_exe, args: ['run', files('scenarios/loop_bc.lua'), '--set', 'out=' + meson.current_build_dir()],
  depends: all_plugins, suite: 'scenarios', timeout: 120)
test('scenarios/loop_paper', lcem_exe, args: ['run', files('scenarios/loop_paper.lua'), '--set', 'out=' + meson.current_build_dir()],
  depends: all_plugins, suite: 'scenarios', timeout: 120)
test('scenarios/loop_reactions', lcem_exe, args: ['run', files('scenarios/loop_reactions.lua'), '--set', 'out=' + meson.current_build_dir()],
  depends: all_plugins, suite: 'scenarios', timeout: 120)
test('scenarios/loop_cone', lcem_exe, args: ['run', files('scenarios/loop_cone.lua')],
  depends: all_plugins, suite: 'scenarios', timeout: 120)
test('scenarios/loop_outputs', lcem_exe, args: ['run', files('scenarios/loop_outputs.lua')],
  depends: all_plugins, suite: 'scenarios', timeout: 120)
test('scenarios/loop_anticone', lcem_exe, args: ['run', files('scenarios/loop_anticone.lua')],
  depends: all_plugins, suite: 'scenarios', timeout: 400)
test('scenarios/loop_levels', lcem_exe, args: ['run', files('scenarios/loop_levels.lua')],
  depends: all_plugins, suite: 'scenarios', timeout: 120)
# deflation: the three equilibria of a compressed clamped square (docs/landscape.md)
test('scenarios/explore_buckled', lcem_exe,
  args: ['run', files('scenarios/explore_buckled.lua'), '--quiet',
         '--set', 'output=' + meson.current_build_dir() / 'explore_buckled_out'],
  depends: all_plugins, suite: 'scenarios', timeout: 300)
# pseudo-arclength continuation: the same square's branch points vs its eigenvalue crossings
test('scenarios/continuation_buckled', lcem_exe,
  args: ['run', files('scenarios/continuation_buckled.lua'), '--quiet',
         '--set', 'csv=' + meson.current_build_dir() / 'continuation_buckled.csv'],
  depends: all_plugins, suite: 'scenarios', timeout: 300)
# the paper's cases mapped: scripts/study/paper_map_lib.lua on the coarsest mesh (docs/landscape.md)
test('scenarios/paper_map', lcem_exe,
  args: ['run', files('scenarios/paper_map.lua'), '--quiet',
         '--set', 'work=' + meson.current_build_dir() / 'paper_map_out'],
  depends: all_plugins, suite: 'scenarios', timeout: 300)
# bending and secondgrad on a cylinder and a sphere patch (docs/bending.md)
test('scenarios/bending', lcem_exe, args: ['run', files('scenarios/bending.lua')],
  depends: all_plugins, suite: 'scenarios', timeout: 300)
# fields back in Lua (scene:sample, reactions) and field-valued parameters
test('scenarios/sample_fields', lcem_exe, args: ['run', files('scenarios/sample_fields.lua'), '--quiet'],
  depends: all_plugins, suite: 'scenarios')

test('scenarios/edge_sampling', lcem_exe, args: ['run', files('scenarios/edge_sampling.lua'), '--quiet'],
  depends: all_plugins, suite: 'scenarios')
# the Lua reference's checks, the methods' real results against it, field parameters' validation
test('scenarios/api_doc', lcem_exe, args: ['run', files('scenarios/api_doc.lua'), '--quiet'],
  depends: all_plugins, suite: 'scenarios')
# the two examples of docs/lua.md: a cone on a square, a shape programmed by patterned a
test('scenarios/cone_square', lcem_exe, args: ['run', meson.project_source_root() / 'scripts' / 'cone_square.lua',
  '--quiet'], depends: all_plugins, suite: 'scenarios', timeout: 300)
test('scenarios/patterned_strip', lcem_exe, args: ['run', meson.project_source_root() / 'scripts' / 'patterned_strip.lua',
  '--quiet'], depends: all_plugins, suite: 'scenarios', timeout: 600)
# docs/lua.md is current (`lcem doc lua`), and `lcem run SCENE.lua --help`
test('docs/lua', find_program('docs/lua_md.sh'), args: [lcem_exe.full_path(), meson.project_source_root()],
  depends: [lcem_exe] + all_plugins, suite: 'docs', timeout: 300)
# the main job's default backend is the one docs/main_job.md measured fastest
test('docs/main_job', find_program('docs/main_job.sh'), args: [lcem_exe.full_path(), meson.project_source_root()],
  depends: [lcem_exe] + all_plugins, suite: 'docs', timeout: 120)
test('scenarios/check_paper', lcem_exe,
  args: ['check', files('scenarios/check_paper.lua'),
         '--set', 'cells=20x8', '--set', 'pressure=50'],
  depends: all_plugins, suite: 'scenarios')

# ---- discretisation tables for docs/discretisation.md (tools/make_docs_discretisation.sh)
bench_discretisation = executable('bench_discretisation', files('bench/bench_discretisation.c'), include_directories: test_inc,
  dependencies: [lcem_core_dep])
benchmark('discretisation', bench_discretisation, depends: all_plugins, timeout: 1800)

# ---- every backend on the real problem: same final energy from the same start
test('scenarios/backends_agree', lcem_exe, args: ['run', files('scenarios/backends_agree.lua')],
  depends: all_plugins, suite: 'scenarios', timeout: 600)
test('scenarios/levels', lcem_exe, args: ['run', files('scenarios/levels.lua')],
  depends: all_plugins, suite: 'scenarios', timeout: 300)
test('scenarios/backends_convex', lcem_exe, args: ['run', files('scenarios/backends_convex.lua')],
  depends: all_plugins, suite: 'scenarios', timeout: 600)
# the same problem with the Koiter-type bending term instead of the Laplacian
test('scenarios/backends_bending', lcem_exe,
  args: ['run', files('scenarios/backends_convex.lua'), '--set', 'regulariser=bending'],
  env: {'LSAN_OPTIONS': lsan_mpi}, depends: all_plugins, suite: 'scenarios', timeout: 600)
# ---- second-order check and saddle escape on real scenes; the Hessian-free term
# testnohess comes from the test plugins' directory
test('scenarios/saddle', lcem_exe, args: ['run', files('scenarios/saddle.lua')],
  env: {'LCEM_PLUGIN_PATH': meson.current_build_dir() / 'inputs' / 'plugins', 'LSAN_OPTIONS': lsan_mpi},
  depends: all_plugins + test_plugin_modules, suite: 'scenarios', timeout: 600)
test('scenarios/relaxed', lcem_exe, args: ['run', files('scenarios/relaxed.lua')],
  depends: all_plugins, suite: 'scenarios', timeout: 300)

# ---- hard cases (scripts/hard/): every backend per scenario, expected outcome asserted
# (every backend includes petsc where it is built: its MPI_Init leaks under ASan)
foreach name : ['flat_start', 'downup_ell', 'compression', 'boundary_motion', 'inversion', 'cone', 'params']
  test('hard/' + name, lcem_exe, args: ['run', meson.project_source_root() / 'scripts' / 'hard' / name + '.lua', '--quiet'],
    env: {'LSAN_OPTIONS': lsan_mpi}, depends: all_plugins, suite: 'hard', timeout: 300)
endforeach
# flat starts at saddles: five cases x every backend, each through an escape
test('hard/defects', lcem_exe, args: ['run', meson.project_source_root() / 'scripts' / 'hard' / 'defects.lua', '--quiet'],
  env: {'LSAN_OPTIONS': lsan_mpi}, depends: all_plugins, suite: 'hard', timeout: 900)

# ---- checkpoint/restart: interrupt a run that writes checkpoints, restart it
test('inputs/restart', find_program('restart/run.sh'), args: [lcem_exe.full_path()],
  depends: [lcem_exe] + all_plugins, suite: 'inputs', timeout: 600)

# ---- VTU files read back by VTK's own reader (python3-vtk9; skipped without it):
# compressed = raw, FieldData, points = the grid CSV, PVD parts
test('outputs/vtk', find_program('vtk/run.sh'), args: [lcem_exe.full_path(), meson.project_source_root()],
  depends: [lcem_exe] + all_plugins, suite: 'scenarios', timeout: 300)

# ---- fault injection (issue 17): runs killed at random moments (SIGINT, SIGTERM,
# SIGKILL; fixed seed) leave only complete files or none, and the next run no temporary
test('inputs/faults', find_program('faults/run.sh'), args: [lcem_exe.full_path(), '8'],
  depends: [lcem_exe] + all_plugins, suite: 'inputs', timeout: 600)
