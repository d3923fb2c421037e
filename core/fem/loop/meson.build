# core/fem/loop: Loop subdivision elements on unstructured triangle meshes,
# compiled into the core library (the parent's core_src).
core_src += files(
  'trimesh.c',
  'loop_eval.c',
  'meshgen.c',
  'meshgen_polygon.c',
  'loop_net.c',
  'loop_refine.c',
  'msh.c',
  'loop_quad.c',
  'loop_tables.c',
  'loop_bc.c',
  'loop_patches.c',
  'loop_sample.c',
  'loop_locate.c',
)
