texres_test(exr roundtrip bake_exr_to_exr)
