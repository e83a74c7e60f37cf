texres_test(estimate fronto_quad_full_prepass fronto_quad_default_prepass tiled_u4_anisotropic tiled_u4_isotropic texture_transform grazing_plane_full_prepass grazing_plane_default_prepass nearer_quad_decides hidden_texture_unseen blend_surface_passes_rays instance_transform deterministic_across_threads choose_rounding density_formulas options_rejected size_steps_by_profile orthographic_plane default_prepass_size)
# The analytic cases again on the raster pre-pass (llvmpipe in CI), same
# tolerances; skipped (exit 77) only where no EGL display can be had, left
# out where the backend is not built.
if(TEXRES_HAVE_RASTER)
foreach(c fronto_quad_full_prepass fronto_quad_default_prepass tiled_u4_anisotropic tiled_u4_isotropic
    texture_transform grazing_plane_full_prepass grazing_plane_default_prepass nearer_quad_decides
    hidden_texture_unseen blend_surface_passes_rays instance_transform deterministic_across_threads)
  add_test(NAME estimate_raster::${c} COMMAND test_estimate ${c})
  set_tests_properties(estimate_raster::${c} PROPERTIES TIMEOUT 600 SKIP_RETURN_CODE 77
    ENVIRONMENT "XDG_CACHE_HOME=${CMAKE_BINARY_DIR}/test-cache;TEXRES_TEST_METHOD=raster")
endforeach()
endif()
