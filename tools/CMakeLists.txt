add_subdirectory(endoscan)
if(ENDOSCAN_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
