# Instrumented builds (docs/reliability.md): DIASTEREO_SANITIZE adds AddressSanitizer,
# UndefinedBehaviorSanitizer (every finding fatal) and libstdc++'s assertions to everything
# built here; DIASTEREO_FUZZ (clang only) also instruments for libFuzzer and builds the fuzz
# targets of tests/fuzz. scripts/sanitize.sh and scripts/fuzz.sh configure both in one build.
option(DIASTEREO_SANITIZE "Build with ASan + UBSan + _GLIBCXX_ASSERTIONS" OFF)
option(DIASTEREO_FUZZ "Build the libFuzzer targets of tests/fuzz (clang; implies DIASTEREO_SANITIZE)" OFF)

if(DIASTEREO_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "DIASTEREO_FUZZ needs clang (libFuzzer): configure with "
                        "-DCMAKE_CXX_COMPILER=clang++-14 -DCMAKE_C_COMPILER=clang-14")
  endif()
  set(DIASTEREO_SANITIZE ON)
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

if(DIASTEREO_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined
                      -fno-omit-frame-pointer -D_GLIBCXX_ASSERTIONS)
  add_link_options(-fsanitize=address,undefined)
endif()
