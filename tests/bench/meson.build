# One folder per core area; each owns its meson.build.
subdir('model')
subdir('sim')
subdir('kin')
subdir('dyn')
subdir('id')
subdir('daemon')
subdir('fit')
subdir('clients')
