cmake_minimum_required(VERSION 3.16)
project(insect_msgs NONE)
enable_language(C CXX)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(builtin_interfaces REQUIRED)
find_package(std_msgs REQUIRED)
find_package(geometry_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/WingState.msg"
  "msg/WingKinematics.msg"
  "msg/LoadComponents.msg"
  "msg/WingLoads.msg"
  "msg/AeroLoads.msg"
  "msg/BodyState.msg"
  "msg/DisturbanceEvent.msg"
  "msg/Eigenmode.msg"
  "msg/StabilityReport.msg"
  "msg/FlightControl.msg"
  "msg/ClosedLoopReport.msg"
  "srv/InjectDisturbance.srv"
  DEPENDENCIES builtin_interfaces std_msgs geometry_msgs
)

ament_export_dependencies(rosidl_default_runtime)

# The ROS 2 message wheels on PyPI export CMake targets whose include directories name the
# wheel build machine's interpreter (/opt/python/cp311-cp311/...). Those paths do not exist
# here and CMake refuses imported targets with missing include directories, so drop them;
# rosidl_generator_py adds this interpreter's Python and NumPy include directories itself.
option(INSECT_MSGS_STRIP_MISSING_INCLUDES "Drop non-existent include dirs of imported targets" ON)
if(INSECT_MSGS_STRIP_MISSING_INCLUDES)
  # Done last: rosidl_generate_interfaces imports more targets (e.g. service_msgs).
  get_directory_property(_imported_targets IMPORTED_TARGETS)
  foreach(_target IN LISTS _imported_targets)
    get_target_property(_dirs ${_target} INTERFACE_INCLUDE_DIRECTORIES)
    if(_dirs)
      set(_kept "")
      foreach(_dir IN LISTS _dirs)
        if(_dir MATCHES "^/opt/python/" AND NOT EXISTS "${_dir}")
          continue()
        endif()
        list(APPEND _kept "${_dir}")
      endforeach()
      set_target_properties(${_target} PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${_kept}")
    endif()
  endforeach()
endif()

ament_package()
