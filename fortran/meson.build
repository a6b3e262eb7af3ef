# The Fortran core: one static library, the f2py extension erosion._core, and
# the standalone program erosion-sph, all from the same sources (the checks'
# extension erosion_verification._core links the same library: verification/).
# One folder per layer; a module uses only modules of its own folder or of the
# folders above it in this list (docs/architecture.md).
core_sources = files(
  # base: kinds, status codes, kernels, neighbour search, block sums, parameter tables
  'base/sph_kinds.f90',
  'base/sph_timers.f90',
  'base/sph_status.f90',
  'base/sph_kernels.f90',
  'base/sph_neighbours.f90',
  'base/sph_pairsum.f90',
  'base/sph_params.f90',
  # material: equation of state, strength, damage
  'material/sph_eos.f90',
  'material/sph_strength.f90',
  'material/sph_damage.f90',
  # contact: the rigid body and its contact laws
  'contact/sph_contact.f90',
  # solid: configuration and its parameter table, rates, named records, time step
  'solid/sph_solid.f90',
  'solid/sph_solid_params.f90',
  'solid/sph_records.f90',
  'solid/sph_nonlocal.f90',
  'solid/sph_solid_integrator.f90',
  # book: the Liu & Liu fluid reproduction
  'book/sph_fluid.f90',
  'book/sph_fluid_params.f90',
  'book/sph_integrator.f90',
  # rigidplastic: the second, rigid-plastic model of the impact
  'rigidplastic/sph_rigidplastic.f90',
  # api: the parameter tables by name (for the f2py routines and the program)
  'api/sph_tables.f90',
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

# The extension erosion._core: f2py's wrappers of the one file it sees, linked with the core
# library. The checks' extension (verification/meson.build) is made with the same command and
# keywords.
f2py_command = [py, '-m', 'numpy.f2py', '@INPUT@', '-m', '_core', '--lower', '--build-dir', '@OUTDIR@']
f2py_extension_kwargs = {'dependencies': [numpy_dep, f2py_dep, omp], 'link_language': 'fortran', 'install': true}
api_source = files('api/erosion_api.f90')
core_f2py = custom_target('_core_f2py', input: api_source, output: ['_coremodule.c', '_core-f2pywrappers.f'],
  command: f2py_command)
py.extension_module('_core', [api_source, core_f2py, fortranobject_c], link_with: core_lib, subdir: 'erosion',
  kwargs: f2py_extension_kwargs)

# The program uses F2018's `error stop ..., quiet=` for a clean exit status.
app_fflags = fc.get_supported_arguments('-std=f2018', '-Wall', '-fimplicit-none', '-O2', '-fno-backtrace')
executable('erosion-sph', 'app/erosion_sph.f90', 'app/sph_app_solid.f90', 'app/sph_app_deck.f90',
  link_with: core_lib,
  fortran_args: app_fflags,
  dependencies: omp,
  link_language: 'fortran',
  install: true)

# The Fortran unit tests of the material laws: `meson test -C BUILD` (not built by pip;
# tests/verification/test_material_laws.py compiles and runs the same program).
test_material_laws = executable('test_material_laws', 'tests/test_material_laws.f90',
  link_with: core_lib,
  fortran_args: own_fflags,
  dependencies: omp,
  link_language: 'fortran',
  build_by_default: false,
  install: false)
test('material-laws', test_material_laws, timeout: 300)
