cmake_minimum_required(VERSION 3.16)
project(lg_interfaces)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(std_msgs REQUIRED)
find_package(builtin_interfaces REQUIRED)
find_package(action_msgs REQUIRED)

# The ROS wheels' imported *__rosidl_generator_py targets were built on another machine and
# carry include dirs under /opt/python/...; drop those and point at this Python and NumPy.
find_package(Python3 REQUIRED COMPONENTS Interpreter Development NumPy)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/GearState.msg"
  "msg/TireForce.msg"
  "msg/StrutStress.msg"
  "msg/DropResult.msg"
  "msg/ScmProgress.msg"
  "msg/ParetoSet.msg"
  "srv/EvaluateDesigns.srv"
  "srv/RunDrop.srv"
  "action/Optimise.action"
  DEPENDENCIES std_msgs builtin_interfaces action_msgs
)

foreach(dep std_msgs builtin_interfaces action_msgs unique_identifier_msgs service_msgs)
  set(target "${dep}::${dep}__rosidl_generator_py")
  if(TARGET ${target})
    get_target_property(dirs ${target} INTERFACE_INCLUDE_DIRECTORIES)
    if(dirs)
      list(FILTER dirs EXCLUDE REGEX "^/opt/python/")
      list(APPEND dirs ${Python3_INCLUDE_DIRS} ${Python3_NumPy_INCLUDE_DIRS})
      set_target_properties(${target} PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${dirs}")
    endif()
  endif()
endforeach()

ament_export_dependencies(rosidl_default_runtime)
ament_package()
