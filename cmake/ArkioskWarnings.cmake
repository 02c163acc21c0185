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
  # Eigen turns its "malloc is already aligned" path off under ASan and pairs its own
  # aligned allocator with it; Debian's static libceres.a was built with the plain path.
  # The linker keeps one copy of each inline Eigen function, so an ASan build would free
  # with one scheme what it allocated with the other. glibc's (and ASan's) malloc is
  # 16-byte aligned on x86-64 and arm64, which is all Eigen asks for without AVX.
  target_compile_definitions(arkiosk_project_options INTERFACE EIGEN_MALLOC_ALREADY_ALIGNED=1)
  message(STATUS "arkiosk: sanitizers ${_arkiosk_san}")
endif()
