core_src = files(
  'assembly.c', 'boxspline.c', 'outfile.c', 'check.c', 'constraints.c', 'dense.c', 'json.c',
  'mass.c', 'mesh.c', 'pattern.c', 'plugin_loader.c', 'problem.c', 'quadrature.c',
  'reduce.c', 'refine.c', 'sample.c', 'scene.c', 'stability.c', 'tables.c', 'vtu.c', 'csvout.c')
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
  include_directories: [public_inc, core_inc],
  c_args: core_args,
  dependencies: [m_dep, dl_dep, thread_dep, cholmod_dep],
  install: false)

lcem_core_dep = declare_dependency(link_with: liblcem,
  include_directories: [public_inc, core_inc],
  dependencies: [m_dep, dl_dep, thread_dep, cholmod_dep])

install_headers(
  'include/lcem/common.h', 'include/lcem/energy.h', 'include/lcem/param.h',
  'include/lcem/plugin.h', 'include/lcem/solver.h', 'include/lcem/tensor2.h',
  subdir: 'lcem')

lua_src = files('lua_lcem.c', 'lua_output.c', 'lua_params.c', 'main.c')
lcem_exe = executable('lcem', lua_src,
  c_args: core_args,
  dependencies: [lcem_core_dep, lua_dep],
  install: true)
