# Fuzz targets (tests/fuzz/README.md). Two builds use these sources:
# - BL_FUZZ=ON (build-fuzz, clang): one libFuzzer executable per target,
#   fuzz_<target>, linking only the modules its reader needs, everything built
#   with ASan + UBSan + fuzzer coverage.
# - the normal build: fuzz_replay, which runs the targets on the saved
#   findings (tests/fuzz/regressions/<target>/) as ctest cases.
add_library(bl_fuzz_harness STATIC harness.cpp)
target_include_directories(bl_fuzz_harness PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(bl_fuzz_harness PUBLIC bl_base PRIVATE bl_warnings)

# target -> source file and modules
set(BL_FUZZ_TARGETS obj pc2 mdd obj_sequence gltf metadata scene plan analysis_cache texture)
foreach(t obj pc2 mdd obj_sequence gltf metadata)
  set(fuzz_src_${t} target_io.cpp)
  set(fuzz_deps_${t} bl_io)
endforeach()
set(fuzz_src_scene target_scene.cpp)
set(fuzz_deps_scene bl_scene)
set(fuzz_src_plan target_plan.cpp)
set(fuzz_deps_plan bl_synthesis)
set(fuzz_src_analysis_cache target_cache.cpp)
set(fuzz_deps_analysis_cache bl_analysis)
set(fuzz_src_texture target_texture.cpp)
set(fuzz_deps_texture bl_rworld bl_rimage)

if(BL_FUZZ)
  add_custom_target(fuzz_all)
  foreach(t ${BL_FUZZ_TARGETS})
    add_executable(fuzz_${t} fuzz_main.cpp ${fuzz_src_${t}})
    target_compile_definitions(fuzz_${t} PRIVATE FUZZ_TARGET=${t})
    target_link_libraries(fuzz_${t} PRIVATE bl_fuzz_harness ${fuzz_deps_${t}})
    target_link_options(fuzz_${t} PRIVATE -fsanitize=fuzzer)
    add_dependencies(fuzz_all fuzz_${t})
  endforeach()
else()
  set(all_srcs)
  set(all_deps)
  foreach(t ${BL_FUZZ_TARGETS})
    list(APPEND all_srcs ${fuzz_src_${t}})
    list(APPEND all_deps ${fuzz_deps_${t}})
  endforeach()
  list(REMOVE_DUPLICATES all_srcs)
  list(REMOVE_DUPLICATES all_deps)
  add_executable(fuzz_replay replay_main.cpp ${all_srcs})
  target_link_libraries(fuzz_replay PRIVATE bl_fuzz_harness ${all_deps} bl_warnings)
  foreach(t ${BL_FUZZ_TARGETS})
    add_test(NAME Fuzz.Replay.${t}
             COMMAND fuzz_replay ${t} ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${t})
    set_tests_properties(Fuzz.Replay.${t} PROPERTIES TIMEOUT 120 LABELS fuzz)
  endforeach()
endif()
