# Generates Fast DDS C++ types from the ROS 2 IDL in idl/<pkg>/msg/*.idl at build time
# (never committed) and a header of type traits that maps each message class to its
# PubSubType and its ROS / DDS type names.

function(endoscan_generate_idl)
  cmake_parse_arguments(ARG "" "TARGET;IDL_DIR;OUT_DIR" "" ${ARGN})
  file(GLOB all_idls CONFIGURE_DEPENDS ${ARG_IDL_DIR}/*/msg/*.idl)
  set(sources "")
  set(trait_lines "")
  set(include_lines "")
  set(packages "")
  foreach(idl ${all_idls})
    get_filename_component(msg_dir ${idl} DIRECTORY)
    get_filename_component(pkg_dir ${msg_dir} DIRECTORY)
    get_filename_component(pkg ${pkg_dir} NAME)
    list(APPEND packages ${pkg})
    list(APPEND idls_${pkg} ${idl})
  endforeach()
  list(REMOVE_DUPLICATES packages)
  foreach(pkg ${packages})
    set(out ${ARG_OUT_DIR}/${pkg}/msg)
    set(outputs "")
    foreach(idl ${idls_${pkg}})
      get_filename_component(type ${idl} NAME_WE)
      list(APPEND outputs ${out}/${type}.cxx ${out}/${type}.h
        ${out}/${type}PubSubTypes.cxx ${out}/${type}PubSubTypes.h)
      list(APPEND sources ${out}/${type}.cxx ${out}/${type}PubSubTypes.cxx)
      string(APPEND include_lines "#include \"${pkg}/msg/${type}PubSubTypes.h\"\n")
      string(APPEND trait_lines "ENDOSCAN_MSG_TRAITS(${pkg}, ${type})\n")
    endforeach()
    # One JVM start per package: fastddsgen is slow to start. Each run gets its own temporary
    # folder: fastddsgen writes preprocessed copies of included files there under their own
    # names, and parallel runs sharing /tmp overwrite each other's (Header.idl, ...).
    set(tmp ${ARG_OUT_DIR}/.fastddsgen_tmp/${pkg})
    add_custom_command(OUTPUT ${outputs}
      COMMAND ${CMAKE_COMMAND} -E make_directory ${out} ${tmp}
      COMMAND ${FASTDDSGEN} -typeros2 -cs -replace -t ${tmp} -I ${ARG_IDL_DIR} -d ${out} ${idls_${pkg}}
      DEPENDS ${all_idls}
      COMMENT "fastddsgen: ${pkg}"
      VERBATIM)
  endforeach()

  set(traits_header ${ARG_OUT_DIR}/endoscan/msgs.hpp)
  configure_file(${PROJECT_SOURCE_DIR}/cmake/msgs.hpp.in ${traits_header} @ONLY)

  add_library(${ARG_TARGET} STATIC ${sources})
  target_include_directories(${ARG_TARGET} SYSTEM PUBLIC ${ARG_OUT_DIR})
  target_link_libraries(${ARG_TARGET} PUBLIC fastrtps fastcdr)
  # Generated code is not ours to fix: no warnings, no clang-tidy.
  target_compile_options(${ARG_TARGET} PRIVATE -w)
  set_target_properties(${ARG_TARGET} PROPERTIES CXX_CLANG_TIDY "" POSITION_INDEPENDENT_CODE ON)
endfunction()
