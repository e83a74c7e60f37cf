# Fuzz targets (fuzz/README.md). Each target is built twice:
#  - replay_<t>: with replay.c's main, by any compiler, always; ctest runs it
#    over the committed seeds and ../shared and deterministic mutants of
#    each (fuzz::<t>), so `make test` and `make test-asan` replay every
#    corpus through every target;
#  - fuzz_<t>: with libFuzzer (clang, -DTEXRES_FUZZ=ON; `make fuzz`).
set(TEXRES_FUZZ_TARGETS gltf glb obj datauri image envmap bake)
if(NOT TEXRES_WITH_ASSIMP)
  list(REMOVE_ITEM TEXRES_FUZZ_TARGETS obj)
endif()
set(TEXRES_FUZZ_SRC_gltf fuzz_gltf.c)
set(TEXRES_FUZZ_SRC_glb fuzz_gltf.c)
set(TEXRES_FUZZ_DEF_glb FUZZ_GLB)
set(TEXRES_FUZZ_SRC_obj fuzz_obj.c)
set(TEXRES_FUZZ_SRC_datauri fuzz_datauri.c)
set(TEXRES_FUZZ_SRC_image fuzz_image.c)
set(TEXRES_FUZZ_SRC_envmap fuzz_envmap.c)
set(TEXRES_FUZZ_SRC_bake fuzz_bake.c)

# What each replay reads: seeds, then ../shared folders, filtered by name.
set(S "\${TEXRES_SHARED:-${PROJECT_SOURCE_DIR}/../shared}")
set(TEXRES_FUZZ_REPLAY_gltf "--ext .gltf --max-bytes 8000000 \"${S}/conformance\" \"${S}/scenes\"")
set(TEXRES_FUZZ_REPLAY_glb "--ext .glb --max-bytes 8000000 \"${S}/conformance\" \"${S}/scenes\"")
set(TEXRES_FUZZ_REPLAY_obj "--ext .obj --max-bytes 8000000 \"${S}/scenes/obj\"")
set(TEXRES_FUZZ_REPLAY_datauri "")
set(TEXRES_FUZZ_REPLAY_image "--ext .png,.jpg,.jpeg,.webp,.exr,.ktx2 --max-bytes 1500000 \"${S}/conformance\" \"${S}/scenes\" \"${S}/hdri\"")
set(TEXRES_FUZZ_REPLAY_envmap "--ext .exr,.hdr \"${S}/hdri\"")
set(TEXRES_FUZZ_REPLAY_bake "--ext .png,.jpg,.jpeg,.exr --max-bytes 300000 \"${S}/conformance/samples\"")

if(TEXRES_SANITIZE OR TEXRES_FUZZ)
  set(TEXRES_FUZZ_LIMITS "true")
  set(TEXRES_FUZZ_SECONDS 60)
  set(TEXRES_FUZZ_MUTANTS 2)
else()
  set(TEXRES_FUZZ_LIMITS "ulimit -v 4194304")
  set(TEXRES_FUZZ_SECONDS 10)
  set(TEXRES_FUZZ_MUTANTS 8)
endif()

foreach(t ${TEXRES_FUZZ_TARGETS})
  add_executable(replay_${t} ${TEXRES_FUZZ_SRC_${t}} fuzz_common.c replay.c)
  target_compile_options(replay_${t} PRIVATE ${TEXRES_WARNINGS})
  target_compile_definitions(replay_${t} PRIVATE ${TEXRES_FUZZ_DEF_${t}})
  target_include_directories(replay_${t} PRIVATE ${PROJECT_SOURCE_DIR}/src)
  target_link_libraries(replay_${t} PRIVATE texres)
  add_test(NAME fuzz::${t}
    COMMAND sh -c "${TEXRES_FUZZ_LIMITS}; exec '$<TARGET_FILE:replay_${t}>' --max-seconds ${TEXRES_FUZZ_SECONDS} --mutations ${TEXRES_FUZZ_MUTANTS} '${CMAKE_CURRENT_SOURCE_DIR}/seeds/${t}' ${TEXRES_FUZZ_REPLAY_${t}}")
  set_tests_properties(fuzz::${t} PROPERTIES TIMEOUT 600
    ENVIRONMENT "LSAN_OPTIONS=suppressions=${CMAKE_CURRENT_SOURCE_DIR}/lsan.supp")
  if(TEXRES_FUZZ)
    add_executable(fuzz_${t} ${TEXRES_FUZZ_SRC_${t}} fuzz_common.c)
    target_compile_options(fuzz_${t} PRIVATE ${TEXRES_WARNINGS})
    target_compile_definitions(fuzz_${t} PRIVATE ${TEXRES_FUZZ_DEF_${t}})
    target_include_directories(fuzz_${t} PRIVATE ${PROJECT_SOURCE_DIR}/src)
    target_link_libraries(fuzz_${t} PRIVATE texres stdc++)
    target_link_options(fuzz_${t} PRIVATE -fsanitize=fuzzer)
    list(APPEND TEXRES_FUZZ_ALL fuzz_${t})
  endif()
endforeach()
if(TEXRES_FUZZ)
  add_custom_target(fuzz_targets DEPENDS ${TEXRES_FUZZ_ALL})
endif()
