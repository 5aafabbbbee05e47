cmake_minimum_required(VERSION 3.16)
project(gnc_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(std_msgs REQUIRED)
find_package(geometry_msgs REQUIRED)
find_package(builtin_interfaces REQUIRED)

# The ROS 2 PyPI wheels export CMake targets whose include directories point at the
# interpreter they were built with (/opt/python/cp311-cp311/...). Rewrite them to this
# interpreter's Python and NumPy headers, otherwise CMake refuses to generate.
find_package(Python3 REQUIRED COMPONENTS Interpreter Development NumPy)
function(gnc_fix_wheel_include_dirs)
  get_property(_targets DIRECTORY PROPERTY IMPORTED_TARGETS)
  foreach(_t IN LISTS _targets)
    get_target_property(_dirs ${_t} INTERFACE_INCLUDE_DIRECTORIES)
    if(_dirs)
      set(_fixed "")
      foreach(_d IN LISTS _dirs)
        if(_d MATCHES "^/opt/python/")
          if(_d MATCHES "numpy")
            list(APPEND _fixed ${Python3_NumPy_INCLUDE_DIRS})
          else()
            list(APPEND _fixed ${Python3_INCLUDE_DIRS})
          endif()
        else()
          list(APPEND _fixed ${_d})
        endif()
      endforeach()
      list(REMOVE_DUPLICATES _fixed)
      set_target_properties(${_t} PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${_fixed}")
    endif()
  endforeach()
endfunction()
gnc_fix_wheel_include_dirs()

file(GLOB _msg_files RELATIVE ${CMAKE_CURRENT_SOURCE_DIR} msg/*.msg)
list(SORT _msg_files)
rosidl_generate_interfaces(${PROJECT_NAME}
  ${_msg_files}
  DEPENDENCIES std_msgs geometry_msgs builtin_interfaces
)

gnc_fix_wheel_include_dirs()
ament_export_dependencies(rosidl_default_runtime)
ament_package()
