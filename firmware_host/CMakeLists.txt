# firmware_host/: the appliance side. daemon/ -> lscal_daemon (library, for the tests) + lscald;
# ctl/ -> lscalctl. Uses only acquire's interfaces and factory, never a backend header.
add_subdirectory(daemon)
add_subdirectory(ctl)
