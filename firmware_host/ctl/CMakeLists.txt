# lscalctl: the command-line client of lscald's control socket.
add_executable(lscalctl main.cc)
target_link_libraries(lscalctl PRIVATE lscal_daemon lscal::compile_options)
install(TARGETS lscalctl RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
