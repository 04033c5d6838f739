# One folder per core area; each owns its meson.build.
subdir('base')
subdir('model')
subdir('io')
subdir('kin')
subdir('sim')
subdir('dyn')
subdir('id')
subdir('dds')
