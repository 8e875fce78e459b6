# Project-wide warning and sanitizer flags, applied through one interface target
# so that third-party code is not affected.
add_library(lscal_compile_options INTERFACE)
add_library(lscal::compile_options ALIAS lscal_compile_options)
target_compile_options(lscal_compile_options INTERFACE
  -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor -Wold-style-cast
  -Wcast-align -Wunused -Woverloaded-virtual
  -Wimplicit-fallthrough -Wformat=2
  # GCC 12 reports false -Wrestrict positives inside std::string concatenation at -O2/-O3
  # (GCC bug 105329); the warning is noise for this code base.
  $<$<CXX_COMPILER_ID:GNU>:-Wno-restrict>)
if(LSCAL_WERROR)
  target_compile_options(lscal_compile_options INTERFACE -Werror)
endif()
if(LSCAL_SANITIZE)
  target_compile_options(lscal_compile_options INTERFACE
    -fsanitize=${LSCAL_SANITIZE} -fno-omit-frame-pointer -fno-sanitize-recover=all)
  target_link_options(lscal_compile_options INTERFACE -fsanitize=${LSCAL_SANITIZE})
endif()
