project('erosion', 'c', 'fortran',
  version: '0.4.0',
  meson_version: '>= 1.4.0',
  default_options: ['buildtype=release', 'b_ndebug=if-release', 'warning_level=1'])

py = import('python').find_installation(pure: false)
fc = meson.get_compiler('fortran')
omp = dependency('openmp')
numpy_dep = dependency('numpy')

# Flags for the project's own Fortran (not for f2py's generated wrappers).
own_fflags = fc.get_supported_arguments(
  '-std=f2008', '-Wall', '-Wno-maybe-uninitialized', '-fimplicit-none',
  '-O3', '-funroll-loops')
if get_option('native')
  own_fflags += fc.get_supported_arguments('-march=native')
endif

subdir('fortran')
# the checks that are no part of the product: their package and extension (after the core, whose
# library and f2py set-up they use)
subdir('verification')

install_subdir('python/erosion', install_dir: py.get_install_dir())
