if(TEXRES_WITH_WEBP)
texres_test(webp decode_lossless_exact decode_lossy encode_roundtrip limits_and_hostile)
endif()
