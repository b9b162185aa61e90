# The scanning components on the host PC, thin DDS shells around the scan libraries: one
# static library per <name>_component.cpp (so each builds and links on its own), all with the
# same dependencies.
find_package(OpenCV REQUIRED COMPONENTS core imgproc)
file(GLOB component_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_component.cpp)
foreach(source ${component_sources})
  get_filename_component(name ${source} NAME_WE)
  add_library(endoscan_scan_${name} STATIC ${source})
  target_include_directories(endoscan_scan_${name} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(endoscan_scan_${name}
    PUBLIC endoscan_core endoscan_pose_msgs endoscan_scan_checks endoscan_pose_filter
           endoscan_trajectory endoscan_servo endoscan_safety endoscan_stereo_msgs endoscan_marker_calibration ${OpenCV_LIBS}
    PRIVATE endoscan_warnings)
  target_compile_definitions(endoscan_scan_${name} PRIVATE ENDOSCAN_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  foreach(optional endoscan_depth_servo)
    if(TARGET ${optional})
      target_link_libraries(endoscan_scan_${name} PUBLIC ${optional})
    endif()
  endforeach()
endforeach()
# The visual servo's depth channel (a helper class of that component, not a component).
if(TARGET endoscan_scan_visual_servo_component)
  target_sources(endoscan_scan_visual_servo_component PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/depth_servo_shell.cpp)
endif()
