# The library, by layer (dependencies point down: solve/io -> mg -> scene -> problem -> bc -> fem).
core_src = files(
  'fem/assembly.c', 'fem/boxspline.c', 'fem/dense.c', 'fem/mass.c', 'fem/mesh.c',
  'fem/pattern.c', 'fem/pool.c', 'fem/quadrature.c', 'fem/refine.c', 'fem/sample.c', 'fem/tables.c',
  'bc/constraints.c', 'bc/edgefit.c', 'bc/edgefit_single.c', 'bc/gauge.c', 'bc/reduce.c', 'bc/weakbc.c',
  'problem/problem.c',
  'scene/scene.c', 'scene/scene_opts.c', 'scene/scene_edges.c', 'scene/scene_loopbc.c',
  'mg/csr.c', 'mg/transfer.c', 'mg/smooth.c', 'mg/coarse.c', 'mg/mg.c',
  'solve/continuation.c', 'solve/driver.c', 'solve/services.c', 'solve/monitor.c', 'solve/checkpoint.c',
  'solve/solve_opts.c', 'solve/check.c', 'solve/stability.c', 'solve/secondorder.c', 'solve/lobpcg.c', 'solve/blocklanczos.c',
  'solve/refop.c', 'solve/floor.c', 'solve/escape.c', 'solve/hfactor.c', 'solve/deflation.c', 'solve/arclength.c', 'solve/perturb.c',
  'io/outfile.c', 'io/spawn.c', 'io/vtu.c', 'io/fielddata.c', 'io/csvout.c', 'io/json.c', 'io/record.c',
  'io/branchcsv.c',
  'param/schema.c', 'plugin/plugin_loader.c')
subdir('fem/loop')  # adds the Loop discretisation's sources to core_src

core_args = [
  '-DLCEM_BUILD_ROOT="' + meson.project_build_root() + '"',
  '-DLCEM_BUILD_PLUGIN_DIR="' + build_plugin_dir + '"',
  '-DLCEM_INSTALL_PLUGIN_DIR="' + (prefix / plugin_install_dir) + '"',
  '-DLCEM_SOURCE_SHARE_DIR="' + (meson.project_source_root() / 'share') + '"',
  '-DLCEM_INSTALL_SHARE_DIR="' + (prefix / get_option('datadir')) + '"',
  '-DLCEM_NOT_BUILT="' + ', '.join(not_built) + '"',
]

if cholmod_dep.found()
  core_args += '-DLCEM_HAVE_CHOLMOD'
endif
liblcem = static_library('lcem_core', core_src,
  include_directories: [public_inc, core_inc, util_inc],
  c_args: core_args,
  dependencies: [m_dep, dl_dep, thread_dep, cholmod_dep, zlib_dep],
  install: false)

lcem_core_dep = declare_dependency(link_with: liblcem,
  include_directories: [public_inc, core_inc, util_inc],
  dependencies: [m_dep, dl_dep, thread_dep, cholmod_dep, zlib_dep])

install_headers(
  'include/lcem/common.h', 'include/lcem/energy.h', 'include/lcem/param.h',
  'include/lcem/plugin.h', 'include/lcem/solver.h', 'include/lcem/tensor2.h',
  subdir: 'lcem')

lua_src = files('lua/lua_module.c', 'lua/lua_term.c', 'lua/lua_scene.c', 'lua/lua_boundary.c', 'lua/lua_mboundary.c', 'lua/lua_solve.c',
  'lua/lua_scenario_params.c', 'lua/lua_params.c', 'lua/lua_output.c', 'lua/lua_sample.c', 'lua/lua_api.c',
  'lua/lua_process.c', 'lua/lua_explore.c', 'lua/lua_continuation.c', 'lua/lua_mesh.c',
  'cli/main.c', 'cli/run.c', 'cli/guard.c', 'cli/terminal.c', 'cli/plugins.c', 'cli/doc.c')
lcem_exe = executable('lcem', lua_src,
  c_args: core_args,
  dependencies: [lcem_core_dep, lua_dep],
  install: true)
