# erosion_verification: the checks of the solid solver that are no part of the product (the
# total-Lagrangian SPH bar, the finite-element bar, the tensile and neck comparisons). Its
# extension erosion_verification._core holds the total-Lagrangian step and links the product's
# core library (core_lib, fortran/meson.build), so the material laws are the product's own.
tl_lib = static_library('erosion_verification_tl', 'fortran/sph_tlsph.f90',
  link_with: core_lib,
  fortran_args: own_fflags,
  dependencies: omp,
  pic: true)

verification_api = files('fortran/verification_api.f90')
verification_f2py = custom_target('_verification_core_f2py', input: verification_api,
  output: ['_coremodule.c', '_core-f2pywrappers.f'], command: f2py_command)
py.extension_module('_core', [verification_api, verification_f2py, fortranobject_c], link_with: [tl_lib, core_lib],
  subdir: 'erosion_verification', kwargs: f2py_extension_kwargs)

install_subdir('erosion_verification', install_dir: py.get_install_dir())
