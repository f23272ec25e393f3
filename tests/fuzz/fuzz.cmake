# libFuzzer targets (configure with -DAVC_FUZZ=ON and clang: the `fuzz` preset).
# avc_add_fuzzer(NAME SOURCES ... DEPS ...) makes bin/fuzz-<NAME>, built with
# -fsanitize=fuzzer,address,undefined. The libraries named in DEPS (our own static libraries,
# e.g. avc::lms200) are instrumented too (coverage + ASan/UBSan), so the fuzzer sees and checks
# the code under test, not only the harness; consumers of an instrumented library link the
# sanitizer runtimes through its INTERFACE link options. Run one with
#   tools/run_fuzz.sh build/fuzz/bin/fuzz-<NAME> SECONDS
# Seeds: tools/fuzz_seeds.sh (stream_decoder: the real LMS200 corpus; others:
# tests/fuzz/seeds/<NAME>/ if it exists). Append new targets at the end of this file.

if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(WARNING "AVC_FUZZ=ON needs clang (libFuzzer); fuzz targets are not built")
  return()
endif()

set(AVC_FUZZ_SANITIZERS -fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)

# Instruments one of our static libraries for fuzzing (once, however many fuzzers use it).
function(avc_fuzz_instrument tgt)
  if(NOT TARGET ${tgt})
    return()
  endif()
  get_target_property(real ${tgt} ALIASED_TARGET)
  if(real)
    set(tgt ${real})
  endif()
  get_target_property(type ${tgt} TYPE)
  if(NOT type STREQUAL "STATIC_LIBRARY")
    return()
  endif()
  get_property(done TARGET ${tgt} PROPERTY AVC_FUZZ_INSTRUMENTED)
  if(done)
    return()
  endif()
  target_compile_options(${tgt} PRIVATE -fsanitize=fuzzer-no-link ${AVC_FUZZ_SANITIZERS})
  target_link_options(${tgt} INTERFACE -fsanitize=address,undefined)
  set_property(TARGET ${tgt} PROPERTY AVC_FUZZ_INSTRUMENTED TRUE)
endfunction()

function(avc_add_fuzzer name)
  cmake_parse_arguments(F "" "" "SOURCES;DEPS" ${ARGN})
  add_executable(fuzz-${name} ${F_SOURCES})
  target_link_libraries(fuzz-${name} PRIVATE ${F_DEPS})
  avc_set_target_defaults(fuzz-${name})
  target_compile_options(fuzz-${name} PRIVATE -fsanitize=fuzzer ${AVC_FUZZ_SANITIZERS})
  target_link_options(fuzz-${name} PRIVATE -fsanitize=fuzzer,address,undefined)
  foreach(dep IN LISTS F_DEPS)
    avc_fuzz_instrument(${dep})
  endforeach()
  # `cmake --build --preset fuzz --target fuzzers` builds the fuzz targets and nothing else.
  if(NOT TARGET fuzzers)
    add_custom_target(fuzzers)
  endif()
  add_dependencies(fuzzers fuzz-${name})
endfunction()

# LMS200 stream decoder: any bytes in any chunking (codec helper).
avc_add_fuzzer(stream_decoder SOURCES ${CMAKE_CURRENT_LIST_DIR}/fuzz_stream_decoder.cpp DEPS avc::lms200)

# .avcm model loader + classifier on whatever loads (model helper). Seeds: tests/fuzz/seeds/model_loader/.
avc_add_fuzzer(model_loader SOURCES ${CMAKE_CURRENT_LIST_DIR}/fuzz_model_loader.cpp DEPS avc::bow avc::model avc::rec)
