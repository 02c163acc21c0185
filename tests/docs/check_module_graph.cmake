# Compares the Mermaid module graph that configuration wrote with the one between the
# markers in docs/architecture.md.
file(READ "${GENERATED}" generated)
file(READ "${DOC}" doc)
string(FIND "${doc}" "<!-- module-graph:begin -->\n" begin)
string(FIND "${doc}" "<!-- module-graph:end -->" end)
if(begin EQUAL -1 OR end EQUAL -1)
  message(FATAL_ERROR "${DOC}: the module-graph markers are missing")
endif()
math(EXPR begin "${begin} + 28")
math(EXPR length "${end} - ${begin}")
string(SUBSTRING "${doc}" ${begin} ${length} documented)
if(NOT documented STREQUAL generated)
  message(FATAL_ERROR "${DOC} shows a module graph that differs from the build's.\n"
                      "Documented:\n${documented}\nBuilt (${GENERATED}):\n${generated}")
endif()
message(STATUS "module graph in ${DOC} matches the build")
