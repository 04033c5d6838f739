loopback_xml = meson.current_source_dir() / 'cyclonedds' / 'loopback.xml'
loopback_uri = 'file://' + loopback_xml
install_data('gaitd.conf', install_dir : get_option('sysconfdir') / 'gaitid')
install_data('systemd' / 'gaitd.service', install_dir : 'lib' / 'systemd' / 'system')
