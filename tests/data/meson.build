# One folder per core area; each owns its meson.build.
subdir('io')
subdir('kin')
subdir('sim')
subdir('dyn')
subdir('id')
subdir('fit')
