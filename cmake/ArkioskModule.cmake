# arkiosk_module(): one library per module, one public header folder, and the
# one-way dependency rule of docs/architecture.md checked at configure time.
#
#   arkiosk_module(<name> KIND <kind> SOURCES <files...>
#                  [MODULES <arkiosk modules it uses>]
#                  [PUBLIC_LIBS <third-party targets in its public header>]
#                  [PRIVATE_LIBS <third-party targets used inside>])
#
# Creates the target arkiosk_<name> (alias arkiosk::<name>) whose public headers live
# in <dir>/include/arkiosk/<name>/; without SOURCES it is header-only (INTERFACE).
# KIND says where the module sits in the house.

# Which kinds a kind may depend on, down the table of the design guide.
set(_arkiosk_may_use_protocol "")
set(_arkiosk_may_use_firmware "protocol;firmware")
set(_arkiosk_may_use_core     "")
set(_arkiosk_may_use_driver   "core;protocol")
set(_arkiosk_may_use_calib    "core")
set(_arkiosk_may_use_world    "core")
set(_arkiosk_may_use_render   "core;world")
set(_arkiosk_may_use_physics  "core;world")
# The rooms made from the appliance (docs/architecture.md), then the command line.
set(_arkiosk_may_use_control  "core;driver;world;render;physics")
set(_arkiosk_may_use_field    "core;driver;calib;world;render;control")
set(_arkiosk_may_use_runtime  "core;driver;calib;world;render;physics;control;field")
set(_arkiosk_may_use_app      "core;driver;calib;world;render;physics;control;field;runtime")
# hil: everything, other hil modules included (the emulators share hil_umockdev's testbed).
set(_arkiosk_may_use_hil      "protocol;firmware;core;driver;calib;world;render;physics;control;field;runtime;app;hil")

set_property(GLOBAL PROPERTY ARKIOSK_MODULES "")
set_property(GLOBAL PROPERTY ARKIOSK_MODULE_EDGES "")

function(arkiosk_module name)
  cmake_parse_arguments(M "" "KIND" "SOURCES;MODULES;PUBLIC_LIBS;PRIVATE_LIBS" ${ARGN})
  if(NOT DEFINED _arkiosk_may_use_${M_KIND})
    message(FATAL_ERROR "arkiosk_module(${name}): unknown KIND '${M_KIND}'")
  endif()
  set(include_dir "${CMAKE_CURRENT_SOURCE_DIR}/include")
  if(NOT IS_DIRECTORY "${include_dir}/arkiosk/${name}")
    message(FATAL_ERROR "arkiosk_module(${name}): public headers belong in ${include_dir}/arkiosk/${name}/")
  endif()

  foreach(dep IN LISTS M_MODULES)
    get_property(dep_kind GLOBAL PROPERTY ARKIOSK_KIND_${dep})
    if(NOT dep_kind)
      message(FATAL_ERROR "arkiosk_module(${name}): module '${dep}' is not defined yet; "
                          "add_subdirectory() order must follow the dependency order")
    endif()
    if(NOT dep_kind IN_LIST _arkiosk_may_use_${M_KIND})
      message(FATAL_ERROR "arkiosk_module(${name}): a ${M_KIND} module may not depend on "
                          "'${dep}' (a ${dep_kind} module); allowed: ${_arkiosk_may_use_${M_KIND}}")
    endif()
  endforeach()

  list(TRANSFORM M_MODULES PREPEND "arkiosk::" OUTPUT_VARIABLE module_targets)
  if(M_SOURCES)
    add_library(arkiosk_${name} ${M_SOURCES})
    target_include_directories(arkiosk_${name} PUBLIC "${include_dir}")
    target_link_libraries(arkiosk_${name}
      PUBLIC ${module_targets} ${M_PUBLIC_LIBS}
      PRIVATE ${M_PRIVATE_LIBS} arkiosk_project_options)
  else()
    add_library(arkiosk_${name} INTERFACE)
    target_include_directories(arkiosk_${name} INTERFACE "${include_dir}")
    target_link_libraries(arkiosk_${name} INTERFACE ${module_targets} ${M_PUBLIC_LIBS})
  endif()
  add_library(arkiosk::${name} ALIAS arkiosk_${name})

  set_property(GLOBAL PROPERTY ARKIOSK_KIND_${name} "${M_KIND}")
  set_property(GLOBAL APPEND PROPERTY ARKIOSK_MODULES "${name}")
  foreach(dep IN LISTS M_MODULES)
    set_property(GLOBAL APPEND PROPERTY ARKIOSK_MODULE_EDGES "${name} --> ${dep}")
  endforeach()
  foreach(lib IN LISTS M_PUBLIC_LIBS M_PRIVATE_LIBS)
    string(REGEX REPLACE "^.*::" "" short "${lib}")
    set_property(GLOBAL APPEND PROPERTY ARKIOSK_MODULE_EDGES "${name} -.-> ${short}")
  endforeach()
endfunction()

# Writes the module graph as a Mermaid block; tests/ compares it with docs/architecture.md.
function(arkiosk_write_module_graph file)
  get_property(edges GLOBAL PROPERTY ARKIOSK_MODULE_EDGES)
  set(text "```mermaid\ngraph TD\n")
  foreach(edge IN LISTS edges)
    string(APPEND text "  ${edge}\n")
  endforeach()
  string(APPEND text "```\n")
  file(WRITE "${file}" "${text}")
endfunction()
