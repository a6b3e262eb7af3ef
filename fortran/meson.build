# The Fortran core: one static library, the f2py extension erosion._core, and
# the standalone program erosion-sph, all from the same sources.
core_sources = files(
  'sph_kinds.f90',
  'sph_status.f90',
  'sph_kernels.f90',
  'sph_neighbours.f90',
  'sph_pairsum.f90',
  'sph_fluid.f90',
  'sph_params.f90',
  'sph_fluid_params.f90',
  'sph_integrator.f90',
  'sph_eos.f90',
  'sph_strength.f90',
  'sph_damage.f90',
  'sph_solid.f90',
  'sph_solid_params.f90',
  'sph_tables.f90',
  'sph_contact.f90',
  'sph_records.f90',
  'sph_solid_integrator.f90',
  'sph_rigidplastic.f90',
)

core_lib = static_library('erosion_core', core_sources,
  fortran_args: own_fflags,
  dependencies: omp,
  pic: true)

incdir_f2py = run_command(py,
  ['-c', 'import numpy.f2py; print(numpy.f2py.get_include())'],
  check: true).stdout().strip()
f2py_dep = declare_dependency(compile_args: ['-I' + incdir_f2py])
fortranobject_c = incdir_f2py / 'fortranobject.c'

api_source = files('api/erosion_api.f90')
core_f2py = custom_target('_core_f2py',
  input: api_source,
  output: ['_coremodule.c', '_core-f2pywrappers.f'],
  command: [py, '-m', 'numpy.f2py', '@INPUT@', '-m', '_core', '--lower', '--build-dir', '@OUTDIR@'])

py.extension_module('_core',
  [api_source, core_f2py, fortranobject_c],
  link_with: core_lib,
  dependencies: [numpy_dep, f2py_dep, omp],
  link_language: 'fortran',
  subdir: 'erosion',
  install: true)

# The program uses F2018's `error stop ..., quiet=` for a clean exit status.
app_fflags = fc.get_supported_arguments('-std=f2018', '-Wall', '-fimplicit-none', '-O2', '-fno-backtrace')
executable('erosion-sph', 'app/erosion_sph.f90', 'app/sph_app_solid.f90', 'app/sph_app_deck.f90',
  link_with: core_lib,
  fortran_args: app_fflags,
  dependencies: omp,
  link_language: 'fortran',
  install: true)
