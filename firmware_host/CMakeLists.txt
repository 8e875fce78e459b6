# firmware_host/: the lscald daemon and lscalctl. Filled by the daemon work.
