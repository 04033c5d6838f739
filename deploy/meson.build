loopback_xml = meson.current_source_dir() / 'cyclonedds' / 'loopback.xml'
loopback_uri = 'file://' + loopback_xml
install_data('gaitd.conf', install_dir : get_option('sysconfdir') / 'gaitid')
# Cyclone DDS configurations: loopback.xml is where an installed `gait`
# looks when CYCLONEDDS_URI is unset (<bindir>/../share/gaitid/cyclonedds);
# site.xml is the annotated example to adapt as /etc/gaitid/cyclonedds.xml.
install_data('cyclonedds' / 'loopback.xml', 'cyclonedds' / 'site.xml',
  install_dir : get_option('datadir') / 'gaitid' / 'cyclonedds')
install_data('systemd' / 'gaitd.service', 'systemd' / 'gait-qtm-bridge@.service',
  install_dir : 'lib' / 'systemd' / 'system')
# DDS Security: the site kit, its systemd drop-in and notes (deploy/security)
install_data('security' / 'gait-security-kit', install_dir : get_option('bindir'),
  install_mode : 'rwxr-xr-x')
install_data('security' / 'gaitd-security.conf', 'security' / 'README.md',
  install_dir : get_option('datadir') / 'gaitid' / 'security')
