add_subdirectory(support)
add_subdirectory(core)
add_subdirectory(interop)
add_subdirectory(integration)
