# The raster pre-pass (built only with libepoxy); cases skip (exit 77) where
# no EGL display can be had, except the one that takes the display away.
if(TEXRES_HAVE_RASTER)
  set(TEXRES_RASTER_CASES samples_match_raytrace samples_match_raytrace_tiled views_take_the_maximum uv_sets_in_two_passes alpha_mask_cutout mirror_heuristics
    no_display_fails_cleanly)
  texres_test(raster ${TEXRES_RASTER_CASES})
  target_compile_definitions(test_raster PRIVATE TEXRES_HAVE_RASTER=1)
  foreach(c ${TEXRES_RASTER_CASES})
    set_tests_properties(raster::${c} PROPERTIES SKIP_RETURN_CODE 77)
  endforeach()
endif()
