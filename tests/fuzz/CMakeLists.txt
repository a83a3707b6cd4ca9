# Fuzz targets (tests/fuzz/README.md). Two builds use these sources:
# - BL_FUZZ=ON (build-fuzz, clang): one libFuzzer executable per target,
#   fuzz_<target>, everything built with ASan + UBSan + fuzzer coverage.
# - the normal build: fuzz_replay, which runs the targets on the saved crash
#   corpus (tests/fuzz/regressions/<target>/) as ctest cases.
# Only the modules that hold the readers (and what they need).
add_library(bl_fuzz_targets STATIC targets.cpp)
target_include_directories(bl_fuzz_targets PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(bl_fuzz_targets PUBLIC bl_io bl_scene bl_synthesis bl_analysis bl_rworld bl_rimage bl_base
                      PRIVATE bl_warnings)

set(BL_FUZZ_TARGETS obj pc2 mdd obj_sequence gltf metadata scene plan analysis_cache texture)

if(BL_FUZZ)
  add_custom_target(fuzz_all)
  foreach(t ${BL_FUZZ_TARGETS})
    add_executable(fuzz_${t} fuzz_main.cpp)
    target_compile_definitions(fuzz_${t} PRIVATE FUZZ_TARGET="${t}")
    target_link_libraries(fuzz_${t} PRIVATE bl_fuzz_targets)
    target_link_options(fuzz_${t} PRIVATE -fsanitize=fuzzer)
    add_dependencies(fuzz_all fuzz_${t})
  endforeach()
else()
  add_executable(fuzz_replay replay_main.cpp)
  target_link_libraries(fuzz_replay PRIVATE bl_fuzz_targets bl_warnings)
  foreach(t ${BL_FUZZ_TARGETS})
    add_test(NAME Fuzz.Replay.${t}
             COMMAND fuzz_replay ${t} ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${t})
    set_tests_properties(Fuzz.Replay.${t} PROPERTIES TIMEOUT 120 LABELS fuzz)
  endforeach()
endif()
