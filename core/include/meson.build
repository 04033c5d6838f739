install_subdir('gait', install_dir : get_option('includedir'))
