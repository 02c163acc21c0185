# Warnings and sanitizers applied to every arkiosk target through arkiosk_project_options.
add_library(arkiosk_project_options INTERFACE)
target_compile_options(arkiosk_project_options INTERFACE
  -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion
  $<$<BOOL:${ARKIOSK_WERROR}>:-Werror>)

if(ARKIOSK_SANITIZE)
  list(JOIN ARKIOSK_SANITIZE "," _arkiosk_san)
  target_compile_options(arkiosk_project_options INTERFACE
    -fsanitize=${_arkiosk_san} -fno-omit-frame-pointer -fno-sanitize-recover=all)
  target_link_options(arkiosk_project_options INTERFACE -fsanitize=${_arkiosk_san})
  message(STATUS "arkiosk: sanitizers ${_arkiosk_san}")
endif()
