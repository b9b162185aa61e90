# An impaired Ethernet link in userspace (loss and delay each way), for kernels without tc
# netem: the virtual-LAN tests' wire between their host-PC and mosaic-PC namespaces.
add_executable(lossy_wire lossy_wire.cpp)
target_link_libraries(lossy_wire PRIVATE CLI11::CLI11 Threads::Threads endoscan_warnings)
