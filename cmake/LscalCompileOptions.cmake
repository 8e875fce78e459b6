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
# Fuzzing (tests/fuzz): every lscal target gets libFuzzer's coverage instrumentation and runs under
# ASan + UBSan, so a finding in a reader is reported where it happens.
if(LSCAL_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "LSCAL_FUZZ=ON needs clang (libFuzzer): configure with -DCMAKE_CXX_COMPILER=clang++ "
                        "-DCMAKE_C_COMPILER=clang")
  endif()
  if(NOT LSCAL_SANITIZE)
    set(LSCAL_SANITIZE "address,undefined")
  endif()
  target_compile_options(lscal_compile_options INTERFACE -fsanitize=fuzzer-no-link)
endif()
if(LSCAL_SANITIZE)
  target_compile_options(lscal_compile_options INTERFACE
    -fsanitize=${LSCAL_SANITIZE} -fno-omit-frame-pointer -fno-sanitize-recover=all)
  target_link_options(lscal_compile_options INTERFACE -fsanitize=${LSCAL_SANITIZE})
  # Eigen stops trusting glibc's 16-byte malloc alignment under ASan and switches to its own
  # aligned allocator; libceres (not sanitized) keeps the plain one, so Eigen objects crossing the
  # library boundary would be freed with the wrong scheme. Keep the scheme the libraries use.
  target_compile_definitions(lscal_compile_options INTERFACE EIGEN_MALLOC_ALREADY_ALIGNED=1)
endif()
