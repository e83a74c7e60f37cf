if(TEXRES_WITH_OPENEXR)
texres_test(exr roundtrip bake_exr_to_exr)
endif()
